# Position-mode baseline (the seed's condition c): stiff PD at torque level, no model term,
# same saturation as the others. bandwidth_hz chosen by
# `python benchmarks/sweep_gains.py --trials 2` (docs/gain_sweep.md): 10 Hz succeeds on 4/7
# tasks, 20 Hz and above on all 7; the shared rule picks 20 Hz (30 and 50 Hz push harder).
bandwidth_hz: 20.0
