# The adaptive impedance + feedforward controller, shipped default preset (bounds and
# forgetting on, gravity from Pinocchio; see docs/controllers.md).
# bandwidth_hz sets its *initial* weights (the joint-model gain rule at w = 2 pi bandwidth_hz,
# docs/controllers.md). Chosen by `compliant-hand sweep --trials 2` (docs/gain_sweep.md), on
# the tasks of scenario version 2 (collision-free demonstrations, lowered supports, door
# closer, sealed cap): every tested value (5-20 Hz) succeeded on all 7 tasks; the rule
# (success first, then the lowest mean max contact force) picks 5 Hz.
preset: default
bandwidth_hz: 5.0
