# Position-mode baseline (the seed's condition c): stiff PD at torque level, gains from the
# bandwidth in PositionController's docstring; same saturation as the others.
{}
