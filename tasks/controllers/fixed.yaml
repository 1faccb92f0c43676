# Fixed-gain impedance baseline (the seed's condition b): constructor defaults, gravity from
# Pinocchio like the adaptive controller. Gains: see FixedImpedanceController's docstring.
tau_model: gravity
