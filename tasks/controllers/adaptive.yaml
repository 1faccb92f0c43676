# The adaptive impedance + feedforward controller, shipped default preset (bounds and
# forgetting on, gravity from Pinocchio). See AdaptiveImpedanceController's docstring.
preset: default
