# Fixed-gain impedance baseline (the seed's condition b), gravity from Pinocchio like the
# adaptive controller. Gains from the joint-model rule at w = 2 pi bandwidth_hz, zeta = 1
# (docs/controllers.md). bandwidth_hz chosen by `compliant-hand sweep --trials 2`
# (docs/gain_sweep.md) on the version-2 tasks: 5, 10 and 15 Hz succeed on all 7 tasks in
# both trials, 20 Hz in 93 % and 30 Hz in 86 % of the runs; the same rule as for the other
# controllers (success first, then the lowest mean max contact force) picks 5 Hz, the lowest
# value tried (it was 15 Hz on the version-1 tasks, whose forces were mostly the hand pushing
# the supports).
tau_model: gravity
bandwidth_hz: 5.0
