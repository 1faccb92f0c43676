# open_door: FF, MF, RF and LF hook a cabinet door's handle bar and pull it towards the wrist,
# against the door's closer; the thumb lies out of the way (THJ4 = 0).
# Fingertip targets are offsets from the door body origin (the hinge) [m]:
#   t = 1.0  over the bar, beyond it;   t = 1.6  down behind it (the pads just clear of the bar);
#   t = 2.2  the hook (the pads 4 mm into the bar's far side): the pulling phase starts at 1.6;
#   t = 4.2  pulled 58 mm towards the wrist: about where the bar is when the door is 0.8 rad
#            open and the fingers are curled round it, so the fingers pull, not crush.
# The leaf stays 20+ mm from the fingers at every angle (the bar stands 20 mm off it, 15 mm
# above its top edge, and the leaf tips away from the hand as it opens).
# Success: the door opens >= 0.5 rad during the pulling phase (door_opening); smoothness:
# door_angle_reversals, door_angle_jerk_rms.
name: open_door
version: 2
description: Hook a cabinet door's handle bar with four fingers and pull it open against its closer (hinge about x).
fingers: [TH, FF, MF, RF, LF]
hand:
  gravity: [0.0, -9.81, 0.0]
  initial_pose: {rh_THJ4: 0.0}
scene: scenes/open_door.xml
objects: [door]
duration: 5.0
demonstrator:
  clearance: 0.006
  max_residual: 0.002
  keyframes:
    - {t: 0.0}
    - {t: 1.0, relative_to: door, tips: {rh_fftip: [0.033, 0.082, 0.043], rh_mftip: [0.011, 0.082, 0.043], rh_rftip: [-0.011, 0.082, 0.043], rh_lftip: [-0.033, 0.082, 0.043]}}
    - {t: 1.6, relative_to: door, tips: {rh_fftip: [0.033, 0.062, 0.041], rh_mftip: [0.011, 0.062, 0.041], rh_rftip: [-0.011, 0.062, 0.041], rh_lftip: [-0.033, 0.062, 0.041]}}
    - {t: 2.2, relative_to: door, tips: {rh_fftip: [0.033, 0.062, 0.033], rh_mftip: [0.011, 0.062, 0.033], rh_rftip: [-0.011, 0.062, 0.033], rh_lftip: [-0.033, 0.062, 0.033]}}
    - {t: 4.2, relative_to: door, tips: {rh_fftip: [0.033, 0.07, -0.025], rh_mftip: [0.011, 0.07, -0.025], rh_rftip: [-0.011, 0.07, -0.025], rh_lftip: [-0.033, 0.07, -0.025]}}
    - {t: 5.0}
teleop: {bias_std: 0.03, noise_std: 0.01, rate_hz: 30.0, latency: 0.05}
success: {kind: door, joint: door_hinge, min_angle: 0.5, phase_start: 1.6}
