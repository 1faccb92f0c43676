"""Controllers: the seed's adaptive impedance controller, two baselines, the safety layer.

All three controllers share :class:`Controller` (target filter → sensor watchdog → model
term → advance → gains → saturation) and return a :class:`ControlOutput`; their default
gains come from the whole joint model (:mod:`~compliant_hand.controllers.gains`)::

    ctrl = AdaptiveImpedanceController(hand)
    ctrl.reset(q0)
    out = ctrl.compute(q, v, q_des, dt)        # out.tau, out.stiffness, out.damping, ...

A new controller implements :meth:`Controller.advance` and :meth:`Controller.gains`; a new
model term is registered with :func:`register_model_term`. See docs/controllers.md.
"""

from compliant_hand.controllers.adaptive_impedance_controller import (
    DEFAULT_RATE_PER_INERTIA,
    PRESETS,
    AdaptiveImpedanceController,
)
from compliant_hand.controllers.basis import PhaseBasis, gaussian_basis
from compliant_hand.controllers.controller import TAU_MODELS, Controller, ControlOutput, Gains
from compliant_hand.controllers.fixed_impedance_controller import (
    FixedImpedanceController,
    default_impedance_gains,
)
from compliant_hand.controllers.gains import (
    GainLimitWarning,
    JointModel,
    default_gains,
    gain_bounds,
    joint_model,
)
from compliant_hand.controllers.model_terms import MODEL_TERMS, ModelTerm, register_model_term
from compliant_hand.controllers.position_controller import PositionController
from compliant_hand.controllers.registry import (
    CONTROLLERS,
    allowed_parameters,
    controller_config,
    from_config,
    make_controller,
)
from compliant_hand.controllers.safety import TargetFilter, saturate
from compliant_hand.controllers.watchdog import SensorWatchdog

__all__ = [
    "CONTROLLERS",
    "DEFAULT_RATE_PER_INERTIA",
    "MODEL_TERMS",
    "PRESETS",
    "TAU_MODELS",
    "AdaptiveImpedanceController",
    "ControlOutput",
    "Controller",
    "FixedImpedanceController",
    "GainLimitWarning",
    "Gains",
    "JointModel",
    "ModelTerm",
    "PhaseBasis",
    "PositionController",
    "SensorWatchdog",
    "TargetFilter",
    "allowed_parameters",
    "controller_config",
    "default_gains",
    "default_impedance_gains",
    "from_config",
    "gain_bounds",
    "gaussian_basis",
    "joint_model",
    "make_controller",
    "register_model_term",
    "saturate",
]
