"""Controllers: the seed's adaptive impedance controller, two baselines, the safety layer.

All three controllers share :class:`Controller` (target filter → control law →
saturation) and return a :class:`ControlOutput`::

    ctrl = AdaptiveImpedanceController(hand)
    ctrl.reset(q0)
    out = ctrl.compute(q, v, q_des, dt)        # out.tau, out.stiffness, out.damping, ...
"""

from compliant_hand.controllers.adaptive_impedance_controller import AdaptiveImpedanceController
from compliant_hand.controllers.basis import PhaseBasis, gaussian_basis
from compliant_hand.controllers.controller import TAU_MODELS, Controller, ControlOutput
from compliant_hand.controllers.fixed_impedance_controller import (
    FixedImpedanceController,
    default_impedance_gains,
)
from compliant_hand.controllers.position_controller import PositionController
from compliant_hand.controllers.registry import (
    CONTROLLERS,
    PRESETS,
    allowed_parameters,
    from_config,
    make_controller,
)
from compliant_hand.controllers.safety import TargetFilter, saturate

__all__ = [
    "CONTROLLERS",
    "PRESETS",
    "TAU_MODELS",
    "AdaptiveImpedanceController",
    "ControlOutput",
    "Controller",
    "FixedImpedanceController",
    "PhaseBasis",
    "PositionController",
    "TargetFilter",
    "allowed_parameters",
    "default_impedance_gains",
    "from_config",
    "gaussian_basis",
    "make_controller",
    "saturate",
]
