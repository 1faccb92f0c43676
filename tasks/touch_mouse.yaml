# touch_mouse: rest all five fingertips on a curved mouse-like surface with small forces.
# Tip targets are offsets from the mouse centre [m]: first 12 mm above the surface, then
# 4 mm inside it (a teleoperator's hand does not stop at the surface). Metrics: contact
# points per finger region, normal forces, contact dispersion, slip events.
name: touch_mouse
version: 1
description: Touch a mouse-like curved surface with five fingertips and keep stable, light contact.
fingers: [TH, FF, MF, RF, LF]
hand:
  gravity: [0.0, -9.81, 0.0]
  initial_pose: {rh_THJ4: 0.5}
scene: scenes/touch_mouse.xml
objects: [mouse]
duration: 5.0
demonstrator:
  keyframes:
    - {t: 0.0}
    - {t: 1.5, relative_to: mouse, tips: {rh_fftip: [0.0303, 0.0264, 0.0352], rh_mftip: [0.0073, 0.0324, 0.0415], rh_rftip: [-0.0143, 0.033, 0.0344], rh_lftip: [-0.0357, 0.0263, 0.021], rh_thtip: [0.0497, 0.0119, -0.0183]}}
    - {t: 2.5, relative_to: mouse, tips: {rh_fftip: [0.0221, 0.0133, 0.031], rh_mftip: [0.0055, 0.0171, 0.0371], rh_rftip: [-0.0109, 0.0178, 0.0309], rh_lftip: [-0.0263, 0.0135, 0.0186], rh_thtip: [0.035, 0.006, -0.0159]}}
    - {t: 5.0}
teleop: {bias_std: 0.03, noise_std: 0.01, rate_hz: 30.0, latency: 0.05}
success: {kind: touch, surface: mouse, fingers: [FF, MF, RF, LF], settle_time: 3.0, min_contact_fraction: 0.8, slip_threshold: 0.003, slip_window: 0.05}
