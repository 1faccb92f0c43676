# turn_cap: five fingertips grip a screw cap by its rim and twist it: the thumb on the near
# (wrist-side) edge, FF, MF, RF and LF on the far edge, like a hand unscrewing a lid.
# Key poses (fingertip frames, offsets from the cap's centre [m]):
#   t = 0.6  the thumb swings out and back, clear of the cap (via point);
#   t = 1.0  pre-grasp: the fingers 7 mm outside the rim; the thumb comes in along the rim's
#            normal, 40 degrees round from the wrist side (a thumb sliding in sideways turns the cap);
#   t = 1.6  the thumb touches the rim; t = 2.0: the fingers touch it;
#   t = 2.4  all five squeeze (the finger pads ~6 mm into the rim, the thumb's ~1.5 mm: the
#            thumb is the strongest digit): the turning phase starts;
#   t = 4.4  the targets have swept 0.30 rad round the cap's axis; friction at the
#            pads is all that can turn it.
# The cap is sealed: it breaks away only above 0.03 N m (seals:), then turns against
# 0.012 N m of friction (see the scene). Success: the cap turns >= 0.15 rad during the
# turning phase (cap_turn; any rotation before it is reported as cap_angle_before_phase).
name: turn_cap
version: 2
description: Grip a sealed screw cap by its rim with five fingertips and twist it against breakaway and friction.
fingers: [TH, FF, MF, RF, LF]
hand:
  gravity: [0.0, -9.81, 0.0]
  initial_pose: {rh_THJ4: 0.6, rh_THJ5: 0.2}
scene: scenes/turn_cap.xml
objects: [cap]
duration: 5.0
demonstrator:
  clearance: 0.005
  max_residual: 0.002
  keyframes:
    - {t: 0.0}
    - {t: 0.6, relative_to: cap, tips: {rh_thtip: [0.04, -0.01, -0.0450]}}
    - {t: 1.0, relative_to: cap, tips: {rh_thtip: [0.0183, 0.0040, -0.0333], rh_fftip: [0.0297, 0.0000, 0.0338], rh_mftip: [0.0159, 0.0000, 0.0421], rh_rftip: [-0.0054, 0.0000, 0.0447], rh_lftip: [-0.0196, 0.0000, 0.0405]}}
    - {t: 1.6, relative_to: cap, tips: {rh_thtip: [0.0183, 0.0040, -0.0333]}}
    - {t: 2.0, relative_to: cap, tips: {rh_fftip: [0.0247, 0.0000, 0.0282], rh_mftip: [0.0132, 0.0000, 0.0351], rh_rftip: [-0.0045, 0.0000, 0.0372], rh_lftip: [-0.0163, 0.0000, 0.0338]}}
    - {t: 2.4, relative_to: cap, tips: {rh_thtip: [0.0176, 0.0040, -0.0320], rh_fftip: [0.0204, 0.0000, 0.0233], rh_mftip: [0.0109, 0.0000, 0.0290], rh_rftip: [-0.0037, 0.0000, 0.0308], rh_lftip: [-0.0135, 0.0000, 0.0279]}}
    - {t: 4.4, relative_to: cap, tips: {rh_thtip: [0.0262, 0.0040, -0.0254], rh_fftip: [0.0126, 0.0000, 0.0283], rh_mftip: [0.0019, 0.0000, 0.0309], rh_rftip: [-0.0126, 0.0000, 0.0283], rh_lftip: [-0.0211, 0.0000, 0.0227]}}
    - {t: 5.0}
teleop: {bias_std: 0.03, noise_std: 0.01, rate_hz: 30.0, latency: 0.05}
seals:
  - {equality: cap_seal, breakaway_torque: 0.03}
success: {kind: cap, joint: cap_hinge, min_angle: 0.15, phase_start: 2.4}
