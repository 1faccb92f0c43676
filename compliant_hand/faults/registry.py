"""The named fault conditions of the campaign, and the joint the single-joint faults hit.

:class:`FaultCondition` bundles what one condition changes (episode hooks, the controller's
model, the plant's friction); :data:`FAULTS` names the conditions the campaign
(``compliant-hand faults``) runs, in report order; :func:`get_fault` looks one up.

:func:`fault_joint` picks the joint of :class:`~compliant_hand.faults.sensing.FrozenJoint`
and :class:`~compliant_hand.faults.actuation.DeadJoint` from the hand's kinematic tree, not
from joint names: the proximal flexion joint (:func:`proximal_flexion_joint`) of the first
finger the task moves, in the order of ``hand.tip_frames``. That is rh_FFJ3 on the Shadow
hand for every registered task, and joint_1.0 (the index finger's) on the Allegro hand.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from compliant_hand.exceptions import InvalidParameterError, UnknownNameError
from compliant_hand.faults.actuation import DeadJoint, TorqueSaturation
from compliant_hand.faults.model import no_armature_hand, scaled_inertia_hand
from compliant_hand.faults.sensing import FrozenJoint, Quantisation, SensorNoise
from compliant_hand.faults.target import DroppedFrames, Jitter, Latency, NonFiniteFrames, TargetJumps
from compliant_hand.hand_model import HandModel

_PARALLEL_COS = 1.0 - 1e-6  # |cos| between two joint axes above which they count as parallel


# ---------------------------------------------------------------------- the faulted joint
def finger_joints_of_tips(hand: HandModel) -> list[tuple[str, list[int]]]:
    """Each fingertip frame with the joints only its finger has.

    Returns ``(tip frame, joint indices)`` in ``hand.tip_frames`` order; the indices (into
    ``hand.joint_names`` and the (nv,) vectors) run from the palm to the tip and leave out
    the joints several fingers share (the wrist). Fingers without a joint of their own are
    left out.
    """
    model = hand.model
    chains = {}
    for tip in hand.tip_frames:
        joint, chain = model.frames[model.getFrameId(tip)].parentJoint, []
        while joint > 0:
            chain.append(joint)
            joint = model.parents[joint]
        chains[tip] = chain[::-1]
    out = []
    for tip, chain in chains.items():
        shared = {j for other, c in chains.items() if other != tip for j in c}
        own = [model.joints[j].idx_v for j in chain if j not in shared]
        if own:
            out.append((tip, own))
    return out


def proximal_flexion_joint(hand: HandModel, tip: str) -> int:
    """Index of the proximal flexion joint of the finger that ends in frame ``tip``.

    That is the finger's first joint (from the palm) whose axis is parallel to the axis of
    its most distal joint: abduction and metacarpal joints before it have other axes
    (rh_FFJ3 for ``rh_fftip`` on the Shadow hand, joint_1.0 for ``link_3.0_tip`` on the
    Allegro hand). The axes are compared in the neutral configuration; parallel flexion
    axes stay parallel in every configuration.
    """
    fingers = dict(finger_joints_of_tips(hand))
    if tip not in fingers:
        raise UnknownNameError("fingertip frame with joints of its own", tip, list(fingers))
    model = hand.model
    data = model.createData()
    jacobian = pin.computeJointJacobians(model, data, pin.neutral(model))  # (6, nv), world frame
    axes = jacobian[3:]  # angular part: column i is joint i's axis (unit for revolute joints)
    distal = axes[:, fingers[tip][-1]]
    for i in fingers[tip]:
        norm = float(np.linalg.norm(axes[:, i]) * np.linalg.norm(distal))
        if norm > 0 and abs(float(axes[:, i] @ distal)) / norm > _PARALLEL_COS:
            return i
    return fingers[tip][-1]  # a prismatic distal joint: no axis to compare with


def fault_joint(task) -> int:
    """The joint (index into ``task.hand.joint_names``) the single-joint faults hit.

    The proximal flexion joint (:func:`proximal_flexion_joint`) of the first fingertip frame
    in ``task.hand.tip_frames`` whose finger the task moves (``task.perturbed_joints``); if
    the task moves no finger of this hand, of the hand's first finger. On the Shadow hand
    this is rh_FFJ3 for every registered task.

    Raises:
        InvalidParameterError: the hand has no fingertip frame with joints of its own.
    """
    hand = task.hand
    fingers = finger_joints_of_tips(hand)
    if not fingers:
        raise InvalidParameterError(
            f"single-joint faults need a finger: hand {hand.name!r} has no fingertip frame with "
            f"joints of its own (tip frames: {list(hand.tip_frames)})"
        )
    moved = [tip for tip, joints in fingers if bool(np.asarray(task.perturbed_joints)[joints].any())]
    return proximal_flexion_joint(hand, (moved or [fingers[0][0]])[0])


# ---------------------------------------------------------------------- the registry
@dataclass(frozen=True)
class FaultCondition:
    """One named condition of the campaign.

    Attributes:
        name: registry key.
        kind: ``"nominal" | "target" | "sensing" | "actuation" | "model"``.
        description: one line for the report.
        hooks: ``task -> [hooks]`` (episode hooks, fresh instances).
        controller_hand: ``(task, seed) -> HandModel`` the controller is built on (default:
            ``task.hand``, the model the plant was built from).
        plant_friction: ``task -> frictionloss (nv,)`` [N m] applied to the plant during the
            episode (``None``: the plant is unchanged).
        params: the condition's parameters (written into the result files).
    """

    name: str
    kind: str
    description: str
    hooks: Callable[[Any], list] = lambda task: []
    controller_hand: Callable[[Any, int], HandModel] | None = None
    plant_friction: Callable[[Any], np.ndarray] | None = None
    params: dict[str, Any] = field(default_factory=dict)


def _single(task, cls, **kw):
    idx = fault_joint(task)
    return [cls(idx, joint_name=task.hand.joint_names[idx], **kw)]


FRICTION_FRACTION = 0.05  # unmodelled Coulomb friction, fraction of each joint's effort limit

_FAULT_JOINT = "the first moved finger's proximal flexion joint (rh_FFJ3 on the Shadow hand)"


def _registry() -> dict[str, FaultCondition]:
    items = [
        FaultCondition("none", "nominal", "no fault (the baseline)"),
        FaultCondition(
            "drop_hold",
            "target",
            "dropped-frame bursts 0.1-1 s, target stops updating",
            lambda task: [DroppedFrames(0.1, 1.0, 1.0, mode="hold")],
        ),
        FaultCondition(
            "drop_nan",
            "target",
            "dropped-frame bursts 0.1-1 s, target NaN",
            lambda task: [DroppedFrames(0.1, 1.0, 1.0, mode="nan")],
        ),
        FaultCondition(
            "nan_frames",
            "target",
            "10% of frames NaN on every joint",
            lambda task: [NonFiniteFrames(0.1, "nan", "all")],
        ),
        FaultCondition(
            "inf_frames",
            "target",
            "10% of frames ±inf on random joints",
            lambda task: [NonFiniteFrames(0.1, "inf", "some")],
        ),
        FaultCondition(
            "jumps_1rad",
            "target",
            "glitches up to 1 rad on 3 joints, 1/s, one frame long",
            lambda task: [TargetJumps(1.0, 1.0)],
        ),
        FaultCondition("latency_50ms", "target", "50 ms extra latency", lambda task: [Latency(0.05)]),
        FaultCondition("latency_200ms", "target", "200 ms extra latency", lambda task: [Latency(0.2)]),
        FaultCondition(
            "jitter_50ms", "target", "per-frame random delay 0-50 ms", lambda task: [Jitter(0.05)]
        ),
        FaultCondition(
            "noise",
            "sensing",
            "Gaussian noise, 0.005 rad on q, 0.05 rad/s on q̇",
            lambda task: [SensorNoise(0.005, 0.05)],
        ),
        FaultCondition(
            "quantise_12bit",
            "sensing",
            "q quantised to 2π/4096 rad",
            lambda task: [Quantisation(2 * math.pi / 4096)],
        ),
        FaultCondition(
            "frozen_joint",
            "sensing",
            f"reading of {_FAULT_JOINT} frozen from t = 0.5 s",
            lambda task: _single(task, FrozenJoint, t_start=0.5),
        ),
        FaultCondition(
            "saturation_50pct",
            "actuation",
            "torque clipped at 50% of the effort limit",
            lambda task: [TorqueSaturation(task.hand.effort_limit, 0.5)],
        ),
        FaultCondition(
            "dead_joint",
            "actuation",
            f"{_FAULT_JOINT} gets zero torque",
            lambda task: _single(task, DeadJoint),
        ),
    ]
    for pct in (10, 20, 30):

        def _scaled_hand(task: Any, seed: int, s: float = pct / 100) -> HandModel:
            return scaled_inertia_hand(task.hand, s, seed)

        items.append(
            FaultCondition(
                f"inertia_pm{pct}",
                "model",
                f"controller's link masses and inertias scaled by 1±{pct / 100:g} (per link)",
                controller_hand=_scaled_hand,
                params={"scale": pct / 100},
            )
        )
    items.append(
        FaultCondition(
            "no_armature",
            "model",
            "controller's model has no armature",
            controller_hand=lambda task, seed: no_armature_hand(task.hand),
        )
    )
    items.append(
        FaultCondition(
            "friction",
            "model",
            f"plant has Coulomb friction {FRICTION_FRACTION:g}× effort limit, model none",
            plant_friction=lambda task: FRICTION_FRACTION * task.hand.effort_limit,
            params={"frictionloss_fraction_of_effort": FRICTION_FRACTION},
        )
    )
    return {f.name: f for f in items}


#: The named fault conditions of the campaign, in report order.
FAULTS: dict[str, FaultCondition] = _registry()


def get_fault(name: str) -> FaultCondition:
    """A condition of :data:`FAULTS` by name."""
    try:
        return FAULTS[name]
    except KeyError:
        raise UnknownNameError("fault", name, list(FAULTS)) from None
