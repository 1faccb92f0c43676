# grasp_cube: thumb (TH), first (FF) and little (LF) fingers, palm facing down.
# The thumb contacts first (from the wrist side) and nudges the object, then FF and LF close
# over its far side. Fingertip targets are offsets from the object's initial centre [m];
# the contact targets lie 3-5 mm (TH) and 7 mm (FF, LF) inside the surface,
# below the object's centre, so that closing pulls the object into the palm, as a teleoperator's would.
# Success: after the support is removed at t = 3.6 s the object stays held for >= 2 s
# without moving more than 15 mm.
name: grasp_cube
version: 1
description: Grasp a wooden cube, 44 mm edge, pine (600 kg/m3) with TH, FF and LF; the support is then removed.
fingers: [TH, FF, LF]
hand:
  gravity: [0.0, -9.81, 0.0]
  initial_pose: {rh_THJ4: 0.6, rh_THJ5: 0.2}
scene: scenes/grasp_cube.xml
objects: [cube]
duration: 6.0
demonstrator:
  keyframes:
    - {t: 0.0}
    - {t: 1.0, relative_to: cube, tips: {rh_thtip: [0.0, -0.0208, -0.0416], rh_fftip: [0.02, 0.004, 0.0401], rh_lftip: [-0.02, 0.004, 0.0401]}}
    - {t: 1.6, relative_to: cube, tips: {rh_thtip: [0.0, -0.0127, -0.0255]}}
    - {t: 1.9, relative_to: cube, tips: {rh_thtip: [0.0, -0.0128, -0.0232]}}
    - {t: 2.6, relative_to: cube, tips: {rh_fftip: [0.0101, -0.0157, 0.0135], rh_lftip: [-0.0101, -0.0157, 0.0135]}}
    - {t: 6.0}
teleop: {bias_std: 0.03, noise_std: 0.01, rate_hz: 30.0, latency: 0.05}
events:
  - {t: 3.6, remove_support: support}
success: {kind: hold, object: cube, min_hold_time: 2.0, max_slip: 0.015}
