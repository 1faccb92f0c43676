"""compliant_hand: model-aware compliant control for dexterous robot hands.

Pinocchio supplies the hand's dynamics (:class:`HandModel`), the controllers turn joint
targets into torques, MuJoCo executes them in task scenarios.
"""

from compliant_hand.controllers import (
    AdaptiveImpedanceController,
    Controller,
    ControlOutput,
    FixedImpedanceController,
    PositionController,
    TargetFilter,
    make_controller,
)
from compliant_hand.exceptions import (
    CompliantHandError,
    InvalidParameterError,
    InvalidStateError,
    JointMapError,
    ModelLoadError,
    UnknownNameError,
)
from compliant_hand.hand_model import HandModel

__version__ = "0.1.0"

__all__ = [
    "AdaptiveImpedanceController",
    "CompliantHandError",
    "ControlOutput",
    "Controller",
    "FixedImpedanceController",
    "PositionController",
    "TargetFilter",
    "make_controller",
    "HandModel",
    "InvalidParameterError",
    "InvalidStateError",
    "JointMapError",
    "ModelLoadError",
    "UnknownNameError",
    "__version__",
]
