# turn_cap: all five fingertips press on the cap's face near its rim, then sweep around its
# axis (a 0.35 rad rotation of the contact targets about y), which only friction can pass on.
# Tip targets are offsets from the cap centre [m], 4-6 mm inside the face. Success: the cap
# turns by at least 0.15 rad.
name: turn_cap
version: 1
description: Press five fingertips on a cap and turn it about its axis (x-z plane rotation).
fingers: [TH, FF, MF, RF, LF]
hand:
  gravity: [0.0, -9.81, 0.0]
  initial_pose: {rh_THJ4: 0.6}
scene: scenes/turn_cap.xml
objects: [cap]
duration: 5.0
demonstrator:
  keyframes:
    - {t: 0.0}
    - {t: 1.5, relative_to: cap, tips: {rh_fftip: [0.02, 0.0125, 0.024], rh_mftip: [0.004, 0.0125, 0.028], rh_rftip: [-0.012, 0.0125, 0.026], rh_lftip: [-0.026, 0.0125, 0.014], rh_thtip: [0.01, 0.0125, -0.026]}}
    - {t: 4.0, relative_to: cap, tips: {rh_fftip: [0.027, 0.0105, 0.0157], rh_mftip: [0.0134, 0.0105, 0.0249], rh_rftip: [-0.0024, 0.0105, 0.0285], rh_lftip: [-0.0196, 0.0105, 0.0221], rh_thtip: [0.0005, 0.0105, -0.0279]}}
    - {t: 5.0}
teleop: {bias_std: 0.03, noise_std: 0.01, rate_hz: 30.0, latency: 0.05}
success: {kind: cap, joint: cap_hinge, min_angle: 0.15}
