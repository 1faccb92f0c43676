"""compliant_hand: model-aware compliant control for dexterous robot hands.

Pinocchio supplies the hand's dynamics (:class:`HandModel`), the controllers turn joint
targets into torques, MuJoCo executes them in task scenarios.

The names below are imported on first use (PEP 562), so ``import compliant_hand`` (and the
``compliant-hand`` command line, which starts with it) loads neither Pinocchio nor any
optional extra until something needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: public name -> the module that defines it (imported when the name is first used).
_LAZY = {
    "AdaptiveImpedanceController": "compliant_hand.controllers",
    "Controller": "compliant_hand.controllers",
    "ControlOutput": "compliant_hand.controllers",
    "FixedImpedanceController": "compliant_hand.controllers",
    "PositionController": "compliant_hand.controllers",
    "TargetFilter": "compliant_hand.controllers",
    "make_controller": "compliant_hand.controllers",
    "CompliantHandError": "compliant_hand.exceptions",
    "InvalidParameterError": "compliant_hand.exceptions",
    "InvalidStateError": "compliant_hand.exceptions",
    "JointMapError": "compliant_hand.exceptions",
    "ModelLoadError": "compliant_hand.exceptions",
    "UnknownNameError": "compliant_hand.exceptions",
    "HandModel": "compliant_hand.hand_model",
}

if TYPE_CHECKING:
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


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'compliant_hand' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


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
