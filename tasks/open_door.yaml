# open_door: all five fingers hook the handle bar and pull it towards the palm.
# Fingertip targets are offsets from the door body origin (the hinge) [m]: over the bar,
# beyond it, down behind it (the hook), then 45 mm towards the palm and the wrist (the pull,
# further than the bar can follow, so the fingers keep pulling as the door swings). Success: the door opens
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
    - {t: 1.0, relative_to: door, tips: {rh_fftip: [0.0330, 0.1161, 0.0654], rh_mftip: [0.0110, 0.1161, 0.0654], rh_rftip: [-0.0110, 0.1161, 0.0654], rh_lftip: [-0.0330, 0.1161, 0.0654]}, joints: {rh_THJ4: 0.9, rh_THJ2: 0.3}}
    - {t: 1.6, relative_to: door, tips: {rh_fftip: [0.0330, 0.0841, 0.0614], rh_mftip: [0.0110, 0.0841, 0.0614], rh_rftip: [-0.0110, 0.0841, 0.0614], rh_lftip: [-0.0330, 0.0841, 0.0614]}}
    - {t: 2.2, relative_to: door, tips: {rh_fftip: [0.0330, 0.0861, 0.0374], rh_mftip: [0.0110, 0.0861, 0.0374], rh_rftip: [-0.0110, 0.0861, 0.0374], rh_lftip: [-0.0330, 0.0861, 0.0374]}}
    - {t: 4.2, relative_to: door, tips: {rh_fftip: [0.0330, 0.1379, 0.0035], rh_mftip: [0.0110, 0.1379, 0.0035], rh_rftip: [-0.0110, 0.1379, 0.0035], rh_lftip: [-0.0330, 0.1379, 0.0035]}, joints: {rh_THJ1: 0.6}}
    - {t: 5.0}
teleop: {bias_std: 0.03, noise_std: 0.01, rate_hz: 30.0, latency: 0.05}
success: {kind: door, joint: door_hinge, min_angle: 0.35}
