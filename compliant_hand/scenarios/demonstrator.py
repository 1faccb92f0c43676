"""The scripted demonstrator: key poses → a smooth joint reference q_ref(t).

Key poses give joint values directly, or fingertip positions that are turned into joint
values by damped least-squares IK on the Pinocchio model (only the joints of the finger
owning each tip move). Targets may lie *inside* an object on purpose: that is how a
teleoperator grasps, and the controllers have to cope.

Between key poses the reference follows a minimum-jerk profile
``q(τ) = q_k + (q_{k+1} − q_k)(10τ³ − 15τ⁴ + 6τ⁵)``.

:class:`~compliant_hand.targets.scripted.ScriptedSource` then stands in for TeachNet's
inaccuracy (bias, per-frame noise, camera rate, latency) when the reference drives a
controller.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from compliant_hand.exceptions import UnknownNameError
from compliant_hand.hand_model import HandModel
from compliant_hand.scenarios.scenario import Keyframe, ScenarioError, ScenarioSpec


def finger_joints(hand: HandModel, finger: str) -> list[int]:
    """Indices of a finger's joints (``"FF"`` → rh_FFJ4..J1)."""
    return [
        i for i, n in enumerate(hand.joint_names) if f"{finger}J" in n.split("_")[-1][:3] and "WR" not in n
    ]


def finger_of_tip(tip: str) -> str:
    """Finger label of a fingertip frame: ``rh_fftip`` -> ``FF``, ``rh_thtip`` -> ``TH``."""
    return tip.split("_")[-1][:2].upper()


def solve_tip_ik(
    hand: HandModel,
    q_start: np.ndarray,
    targets: Mapping[str, np.ndarray],
    *,
    iterations: int = 400,
    damping: float = 1e-4,
) -> tuple[np.ndarray, dict[str, float]]:
    """Move the fingers owning ``targets`` so their tip frames reach the target points.

    Args:
        hand: the hand model (its data buffer is used).
        q_start: initial configuration (nv,) [rad]; joints of other fingers stay as they are.
        targets: tip frame name → target position in the base frame (3,) [m].
        iterations: damped least-squares iterations.
        damping: Levenberg damping [m^2].

    Returns:
        The configuration (within limits) and the remaining distance per tip [m].
    """
    model, data = hand.model, hand.data
    frame_ids = {}
    for tip in targets:
        if not model.existFrame(tip):
            raise UnknownNameError("fingertip frame", tip, hand.tip_frames)
        frame_ids[tip] = model.getFrameId(tip)
    active = np.zeros(hand.nv, dtype=bool)
    for tip in targets:
        active[finger_joints(hand, finger_of_tip(tip))] = True
    q = np.array(q_start, dtype=float)
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    residual = {}
    for _ in range(iterations):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        jac, err = [], []
        for tip, fid in frame_ids.items():
            err.append(np.asarray(targets[tip]) - data.oMf[fid].translation)
            jac.append(pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3])
        J = np.vstack(jac)
        J[:, ~active] = 0.0
        e = np.concatenate(err)
        dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(e.size), e)
        q = np.clip(q + 0.5 * dq, lower, upper)
    for tip, e in zip(frame_ids, err, strict=True):
        residual[tip] = float(np.linalg.norm(e))
    hand._updated = False  # the data buffer no longer matches the last update()
    return q, residual


def resolve_keyframes(
    spec: ScenarioSpec, hand: HandModel, object_positions: Mapping[str, np.ndarray]
) -> tuple[np.ndarray, np.ndarray, dict[float, dict[str, float]]]:
    """Turn the scenario's keyframes into joint-space key poses.

    Args:
        spec: the scenario.
        hand: its hand model.
        object_positions: initial world position of each scenario object (3,) [m].

    Returns:
        Times (K,), key poses (K, nv) and the IK residual per keyframe time and tip [m].
    """
    q = hand.neutral()
    for name, value in spec.initial_pose.items():
        q[hand.joint_index(name)] = value
    q = np.clip(q, hand.lower, hand.upper)
    times, poses, residuals = [], [], {}
    for frame in spec.keyframes:
        q = q.copy()
        for name, value in frame.joints.items():
            try:
                q[hand.joint_index(name)] = value
            except UnknownNameError as exc:
                raise ScenarioError(spec.path, f"keyframe t={frame.t} joints.{name}", str(exc)) from None
        if frame.tips:
            q, residuals[frame.t] = _ik_keyframe(spec, hand, frame, q, object_positions)
        times.append(frame.t)
        poses.append(q)
    return np.array(times), np.array(poses), residuals


def _ik_keyframe(spec, hand, frame: Keyframe, q, object_positions):
    origin = np.zeros(3)
    if frame.relative_to is not None:
        origin = np.asarray(object_positions[frame.relative_to], dtype=float)
    targets = {tip: origin + np.asarray(offset) for tip, offset in frame.tips.items()}
    try:
        return solve_tip_ik(hand, q, targets)
    except UnknownNameError as exc:
        raise ScenarioError(spec.path, f"keyframe t={frame.t} tips", str(exc)) from None


def minimum_jerk(times: np.ndarray, poses: np.ndarray, t: float) -> np.ndarray:
    """Reference at time ``t`` [s] from key poses (K, nv), held before the first and after the last."""
    if t <= times[0]:
        return poses[0].copy()
    if t >= times[-1]:
        return poses[-1].copy()
    k = int(np.searchsorted(times, t, side="right")) - 1
    tau = (t - times[k]) / (times[k + 1] - times[k])
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    return poses[k] + (poses[k + 1] - poses[k]) * s


class Reference:
    """The clean demonstrator reference q_ref(t) (nv,) [rad]."""

    def __init__(self, times: np.ndarray, poses: np.ndarray):
        self.times, self.poses = np.asarray(times, float), np.asarray(poses, float)

    def __call__(self, t: float) -> np.ndarray:
        """Reference at time ``t`` [s] (nv,) [rad]."""
        return minimum_jerk(self.times, self.poses, t)
