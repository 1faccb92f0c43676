# Fixed-gain impedance baseline (the seed's condition b), gravity from Pinocchio like the
# adaptive controller. Gains K = m w^2, D = 2 w m per joint (m: largest M_ii).
# bandwidth_hz chosen by `python benchmarks/sweep_gains.py --trials 2` (docs/gain_sweep.md):
# 5 Hz succeeds on 2/7 tasks, 10 Hz on 4/7, 15 Hz and above on all 7; the same rule as for
# the other controllers (success first, then the lowest mean max contact force) picks 15 Hz.
tau_model: gravity
bandwidth_hz: 15.0
