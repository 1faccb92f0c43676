# The adaptive impedance + feedforward controller, shipped default preset (bounds and
# forgetting on, gravity from Pinocchio; see docs/controllers.md).
# bandwidth_hz sets its *initial* weights (K = m w^2, D = 2 w m). Chosen by
# `python benchmarks/sweep_gains.py --trials 2` (docs/gain_sweep.md): every tested value
# (5-20 Hz) succeeded on all 7 tasks; the rule (success first, then the lowest mean max
# contact force) picks 5 Hz.
preset: default
bandwidth_hz: 5.0
