"""Fault injection: composable hooks around the target, the sensed state, the torque and the model.

Every fault is a :class:`~compliant_hand.hooks.PassThrough` subclass (an episode hook)
whose parameters appear in :meth:`params` and therefore in every result file. Hooks are
reset with a seed at the start of each episode, so a fault draws the same bursts, jumps
and noise for the same seed. They compose: ``run_episode(..., hooks=[Latency(0.1),
SensorNoise(0.005, 0.05)])``.

One module per stage of the loop:

* :mod:`~compliant_hand.faults.target` — what a camera/teleop stream does wrong:
  :class:`DroppedFrames`, :class:`NonFiniteFrames`, :class:`TargetJumps`,
  :class:`Latency`, :class:`Jitter`.
* :mod:`~compliant_hand.faults.sensing` — encoder faults: :class:`SensorNoise`,
  :class:`Quantisation`, :class:`FrozenJoint`.
* :mod:`~compliant_hand.faults.actuation` — motor faults: :class:`TorqueSaturation`,
  :class:`DeadJoint`.
* :mod:`~compliant_hand.faults.model` — model mismatch between the controller's Pinocchio
  model and the MuJoCo plant: :func:`scaled_inertia_hand`, :func:`no_armature_hand`,
  :func:`unmodelled_friction`.
* :mod:`~compliant_hand.faults.registry` — :data:`FAULTS`, the conditions the campaign
  (``compliant-hand faults``) runs, :func:`get_fault`, and :func:`fault_joint`, the joint
  the single-joint faults hit.

Everything is importable from here: ``from compliant_hand.faults import DroppedFrames``.
"""

from __future__ import annotations

from compliant_hand.faults.actuation import DeadJoint, TorqueSaturation
from compliant_hand.faults.model import (
    copy_hand,
    inertia_scales,
    no_armature_hand,
    scaled_inertia_hand,
    unmodelled_friction,
)
from compliant_hand.faults.registry import (
    FAULTS,
    FRICTION_FRACTION,
    FaultCondition,
    fault_joint,
    finger_joints_of_tips,
    get_fault,
    proximal_flexion_joint,
)
from compliant_hand.faults.sensing import FrozenJoint, Quantisation, SensorNoise
from compliant_hand.faults.target import (
    FRAME_RATE_HZ,
    DroppedFrames,
    Jitter,
    Latency,
    NonFiniteFrames,
    TargetJumps,
)

__all__ = [
    "FAULTS",
    "FRAME_RATE_HZ",
    "FRICTION_FRACTION",
    "DeadJoint",
    "DroppedFrames",
    "FaultCondition",
    "FrozenJoint",
    "Jitter",
    "Latency",
    "NonFiniteFrames",
    "Quantisation",
    "SensorNoise",
    "TargetJumps",
    "TorqueSaturation",
    "copy_hand",
    "fault_joint",
    "finger_joints_of_tips",
    "get_fault",
    "inertia_scales",
    "no_armature_hand",
    "proximal_flexion_joint",
    "scaled_inertia_hand",
    "unmodelled_friction",
]
