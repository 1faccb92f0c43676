# touch_mouse: rest all five fingertips on a curved mouse-like surface with small forces.
# Tip targets are offsets from the mouse centre [m]: first 12 mm above the surface, then
# 12 mm inside it (a teleoperator presses until the fingers touch; the TeachNet-like bias
# of ~0.03 rad per joint lifts a fingertip by several mm). Metrics: contact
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
    - {t: 1.5, relative_to: mouse, tips: {rh_fftip: [0.0397, 0.0272, 0.0309], rh_mftip: [0.0135, 0.0326, 0.0392], rh_rftip: [-0.0121, 0.0340, 0.0343], rh_lftip: [-0.0359, 0.0310, 0.0209], rh_thtip: [0.0541, 0.0232, -0.0148]}}
    - {t: 2.5, relative_to: mouse, tips: {rh_fftip: [0.0293, 0.0064, 0.0250], rh_mftip: [0.0105, 0.0096, 0.0330], rh_rftip: [-0.0096, 0.0107, 0.0291], rh_lftip: [-0.0276, 0.0087, 0.0174], rh_thtip: [0.0384, 0.0054, -0.0117]}}
    - {t: 5.0}
teleop: {bias_std: 0.03, noise_std: 0.01, rate_hz: 30.0, latency: 0.05}
success: {kind: touch, surface: mouse, fingers: [FF, MF, RF, LF], settle_time: 3.0, min_contact_fraction: 0.8, slip_threshold: 0.003, slip_window: 0.05}
