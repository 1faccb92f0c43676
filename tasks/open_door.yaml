# open_door: all five fingers hook the handle bar and pull it towards the palm.
# Fingertip targets are offsets from the bar's initial centre (written relative to the door body origin, the hinge, 85 mm above the bar) [m]; the pull targets lie
# beyond the bar, so the fingers keep pulling as the door swings. Success: the door opens
# by at least 0.35 rad (20 degrees).
name: open_door
version: 1
description: Hook a door handle with all five fingers and pull it open (hinge about x).
fingers: [TH, FF, MF, RF, LF]
hand:
  gravity: [0.0, -9.81, 0.0]
  initial_pose: {rh_THJ4: 0.4}
scene: scenes/open_door.xml
objects: [door]
duration: 5.0
demonstrator:
  keyframes:
    - {t: 0.0}
    - {t: 1.2, joints: {rh_FFJ3: 0.0, rh_MFJ3: 0.0, rh_RFJ3: 0.0, rh_LFJ3: 0.0, rh_FFJ2: 0.9, rh_MFJ2: 0.9, rh_RFJ2: 0.9, rh_LFJ2: 0.9, rh_FFJ1: 0.9, rh_MFJ1: 0.9, rh_RFJ1: 0.9, rh_LFJ1: 0.9, rh_THJ4: 0.9, rh_THJ2: 0.3}}
    - {t: 2.0, relative_to: door, tips: {rh_fftip: [0.033, -0.016, -0.089], rh_mftip: [0.011, -0.016, -0.089], rh_rftip: [-0.011, -0.016, -0.089], rh_lftip: [-0.033, -0.016, -0.089]}}
    - {t: 4.0, relative_to: door, tips: {rh_fftip: [0.033, 0.028, -0.115], rh_mftip: [0.011, 0.028, -0.115], rh_rftip: [-0.011, 0.028, -0.115], rh_lftip: [-0.033, 0.028, -0.115]}, joints: {rh_THJ1: 0.6}}
    - {t: 5.0}
teleop: {bias_std: 0.03, noise_std: 0.01, rate_hz: 30.0, latency: 0.05}
success: {kind: door, joint: door_hinge, min_angle: 0.35}
