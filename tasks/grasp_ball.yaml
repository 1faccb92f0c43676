# grasp_ball: thumb (TH), first (FF) and little (LF) fingers, palm facing down; the
# thumb opposes FF and LF across the object (near = wrist side, far = fingertip side).
# Key poses (fingertip frames, offsets from the object's initial centre [m]):
#   t = 0.6  the thumb swings out and back, clear of the object (via point);
#   t = 1.0  pre-grasp: TH just short of the near side, FF and LF 22 mm beyond the far side;
#   t = 1.5  the thumb touches first;
#   t = 2.4  FF and LF touch the far side;
#   t = 3.0  all three squeeze: the pads 4-6 mm into the surface.
# The tip frames sit inside the fingertips, so a target "inside" is measured on the pads
# (the hand placed at q_ref, MuJoCo's distance to the object). The IK keeps every key pose
# >= 6 mm from the support (demonstrator.clearance), and the task refuses a
# reference that comes within 1 mm of it at any 10 ms sample.
# At t = 3.6 s the support starts going down (50 mm in 0.5 s, minimum jerk); success: the
# object stays within 15 mm for >= 2 s with TH, FF and LF each on it for >= 80 % of the hold.
name: grasp_ball
version: 2
description: Grasp a ball, 50 mm diameter (tennis-ball mass scaled) with TH, FF and LF; the support is then lowered.
fingers: [TH, FF, LF]
hand:
  gravity: [0.0, -9.81, 0.0]
  initial_pose: {rh_THJ4: 0.6, rh_THJ5: 0.2}
scene: scenes/grasp_ball.xml
objects: [ball]
duration: 6.0
demonstrator:
  clearance: 0.006
  max_residual: 0.002
  keyframes:
    - {t: 0.0}
    - {t: 0.6, relative_to: ball, tips: {rh_thtip: [0.0400, -0.0100, -0.0400]}}
    - {t: 1.0, relative_to: ball, tips: {rh_thtip: [0.0040, -0.0040, -0.0330], rh_fftip: [0.0120, -0.0060, 0.0470], rh_lftip: [-0.0120, -0.0060, 0.0470]}}
    - {t: 1.5, relative_to: ball, tips: {rh_thtip: [0.0000, -0.0040, -0.0330]}}
    - {t: 2.4, relative_to: ball, tips: {rh_fftip: [0.0120, -0.0060, 0.0305], rh_lftip: [-0.0120, -0.0060, 0.0305]}}
    - {t: 3.0, relative_to: ball, tips: {rh_thtip: [0.0000, -0.0040, -0.0290], rh_fftip: [0.0120, -0.0060, 0.0250], rh_lftip: [-0.0120, -0.0060, 0.0250]}}
    - {t: 6.0}
teleop: {bias_std: 0.03, noise_std: 0.01, rate_hz: 30.0, latency: 0.05}
events:
  - {t: 3.6, lower_support: support, distance: 0.05, duration: 0.5}
success: {kind: hold, object: ball, min_hold_time: 2.0, max_slip: 0.015, fingers: [TH, FF, LF], min_contact_fraction: 0.8}
