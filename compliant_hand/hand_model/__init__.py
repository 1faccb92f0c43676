"""HandModel: the one place Pinocchio lives (see :mod:`compliant_hand.hand_model.model`).

* :mod:`~compliant_hand.hand_model.model`: :class:`HandModel`, its loaders and reads;
* :mod:`~compliant_hand.hand_model.description`: what a hand was loaded from
  (:class:`Description`) and the URDF helpers (:func:`balance_urdf_inertias`);
* :mod:`~compliant_hand.hand_model.mujoco_import`: the Pinocchio model of a compiled
  MuJoCo model (:meth:`HandModel.from_mujoco`).
"""

from compliant_hand.hand_model.description import Description, balance_urdf_inertias
from compliant_hand.hand_model.model import STANDARD_GRAVITY, HandModel
from compliant_hand.hand_model.validation import check_vector

__all__ = ["STANDARD_GRAVITY", "Description", "HandModel", "balance_urdf_inertias", "check_vector"]
