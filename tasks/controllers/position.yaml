# Position-mode baseline (the seed's condition c): stiff PD at torque level, no model term,
# same saturation as the others. bandwidth_hz chosen by `compliant-hand sweep --trials 2`
# (docs/gain_sweep.md) on the version-2 tasks: 10 Hz succeeds in every run, 20 Hz in 93 %,
# 30 Hz in 86 % and 50 Hz in 71 % (the stiffer servo loses the ball and the cylinder);
# the shared rule picks 10 Hz, the lowest value tried (it was 20 Hz on the version-1 tasks).
bandwidth_hz: 10.0
