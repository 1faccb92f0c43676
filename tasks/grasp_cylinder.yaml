# grasp_cylinder: thumb (TH), first (FF) and little (LF) fingers, palm facing down.
# The thumb contacts first (from the wrist side) and nudges the object, then FF and LF close
# over its far side. Fingertip targets are offsets from the object's initial centre [m];
# the contact targets lie 3-5 mm (TH) and 7 mm (FF, LF) inside the surface,
# below the object's centre, so that closing pulls the object into the palm, as a teleoperator's would.
# Success: after the support is removed at t = 3.6 s the object stays held for >= 2 s
# without moving more than 15 mm.
name: grasp_cylinder
version: 1
description: Grasp a wooden cylinder, 42 mm diameter x 60 mm, axis along x, across the fingers with TH, FF and LF; the support is then removed.
fingers: [TH, FF, LF]
hand:
  gravity: [0.0, -9.81, 0.0]
  initial_pose: {rh_THJ4: 0.6, rh_THJ5: 0.2}
scene: scenes/grasp_cylinder.xml
objects: [cylinder]
duration: 6.0
demonstrator:
  keyframes:
    - {t: 0.0}
    - {t: 1.0, relative_to: cylinder, tips: {rh_thtip: [0.0, -0.0203, -0.0407], rh_fftip: [0.0196, 0.0039, 0.0392], rh_lftip: [-0.0196, 0.0039, 0.0392]}}
    - {t: 1.6, relative_to: cylinder, tips: {rh_thtip: [0.0, -0.0123, -0.0246]}}
    - {t: 1.9, relative_to: cylinder, tips: {rh_thtip: [0.0, -0.0123, -0.0223]}}
    - {t: 2.6, relative_to: cylinder, tips: {rh_fftip: [0.0096, -0.015, 0.0129], rh_lftip: [-0.0096, -0.015, 0.0129]}}
    - {t: 6.0}
teleop: {bias_std: 0.03, noise_std: 0.01, rate_hz: 30.0, latency: 0.05}
events:
  - {t: 3.6, remove_support: support}
success: {kind: hold, object: cylinder, min_hold_time: 2.0, max_slip: 0.015}
