# open_door: all five fingers hook the handle bar and pull it towards the palm.
# Fingertip targets are offsets from the door body origin (the hinge, 85 mm above the bar) [m]:
# over the bar, beyond it, down behind it (the hook), then towards the palm (the pull, beyond where the
# bar can go, so the fingers keep pulling as the door swings). Success: the door opens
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
    - {t: 1.0, relative_to: door, tips: {rh_fftip: [0.0330, 0.0100, -0.0550], rh_mftip: [0.0110, 0.0100, -0.0550], rh_rftip: [-0.0110, 0.0100, -0.0550], rh_lftip: [-0.0330, 0.0100, -0.0550]}, joints: {rh_THJ4: 0.9, rh_THJ2: 0.3}}
    - {t: 1.6, relative_to: door, tips: {rh_fftip: [0.0330, -0.0220, -0.0590], rh_mftip: [0.0110, -0.0220, -0.0590], rh_rftip: [-0.0110, -0.0220, -0.0590], rh_lftip: [-0.0330, -0.0220, -0.0590]}}
    - {t: 2.2, relative_to: door, tips: {rh_fftip: [0.0330, -0.0200, -0.0830], rh_mftip: [0.0110, -0.0200, -0.0830], rh_rftip: [-0.0110, -0.0200, -0.0830], rh_lftip: [-0.0330, -0.0200, -0.0830]}}
    - {t: 4.2, relative_to: door, tips: {rh_fftip: [0.0330, 0.0300, -0.1030], rh_mftip: [0.0110, 0.0300, -0.1030], rh_rftip: [-0.0110, 0.0300, -0.1030], rh_lftip: [-0.0330, 0.0300, -0.1030]}, joints: {rh_THJ1: 0.6}}
    - {t: 5.0}
teleop: {bias_std: 0.03, noise_std: 0.01, rate_hz: 30.0, latency: 0.05}
success: {kind: door, joint: door_hinge, min_angle: 0.35}
