"""The scripted demonstrator: key poses → a smooth joint reference q_ref(t).

Key poses give joint values directly, or fingertip positions that are turned into joint
values by damped least-squares IK on the Pinocchio model (only the joints of the finger
owning each tip move). Targets may lie *inside* an object on purpose: that is how a
teleoperator grasps, and the controllers have to cope. They may not bring the hand into
the *scenery* (supports, frames, bottles): with a :class:`SceneryClearance` the IK also
keeps every hand geom at least ``clearance`` from every scenery geom (MuJoCo's
``mj_geomDistance`` on the task model, one extra least-squares row per pair closer than
that, pushing the hand's nearest point away along the separating direction).

Between key poses the reference follows a minimum-jerk profile
``q(τ) = q_k + (q_{k+1} − q_k)(10τ³ − 15τ⁴ + 6τ⁵)``.

:class:`~compliant_hand.targets.scripted.ScriptedSource` then stands in for TeachNet's
inaccuracy (bias, per-frame noise, camera rate, latency) when the reference drives a
controller.
"""

from __future__ import annotations

import bisect
from collections.abc import Mapping, Sequence

import mujoco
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


class SceneryClearance:
    """Signed distances between the hand's geoms and the scenery's, for a hand configuration.

    Works on its own ``MjData`` of the task model, with every non-hand body at its initial
    pose: nothing of the running plant is touched.

    Args:
        model: the task's MuJoCo model (hand + scene).
        qpos0: the scene's initial ``qpos`` (objects at rest) (nq,).
        qpos_index, dof_index: the hand's joint map (Pinocchio order -> MuJoCo qpos / dof).
        hand_bodies: MuJoCo body ids of the hand's links.
        other_bodies: the body ids checked against (the scenery, or anything).
        cutoff: pairs farther apart than this are reported at this distance [m].
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        qpos0: np.ndarray,
        qpos_index: np.ndarray,
        dof_index: np.ndarray,
        hand_bodies: Sequence[int] | np.ndarray,
        other_bodies: Sequence[int] | np.ndarray,
        cutoff: float = 0.05,
    ):
        self.model, self.data = model, mujoco.MjData(model)
        self.qpos0 = np.array(qpos0, float)
        self.qpos_index, self.dof_index = np.asarray(qpos_index), np.asarray(dof_index)
        self.cutoff = float(cutoff)
        hand, other = set(map(int, hand_bodies)), set(map(int, other_bodies))

        def colliding(g: int) -> bool:
            return bool(model.geom_contype[g] or model.geom_conaffinity[g])

        body = model.geom_bodyid
        h_geoms = [g for g in range(model.ngeom) if int(body[g]) in hand and colliding(g)]
        o_geoms = [g for g in range(model.ngeom) if int(body[g]) in other and colliding(g)]
        self.pairs = [
            (h, o)
            for h in h_geoms
            for o in o_geoms
            if (model.geom_contype[h] & model.geom_conaffinity[o])
            or (model.geom_contype[o] & model.geom_conaffinity[h])
        ]
        self._fromto = np.zeros(6)
        self._jacp = np.zeros((3, model.nv))

    def geom_name(self, g: int) -> str:
        """A geom's name, or ``body/geom<i>``."""
        m = self.model
        return m.geom(g).name or f"{m.body(int(m.geom_bodyid[g])).name}/geom{g}"

    def _pose(self, q: np.ndarray) -> None:
        d = self.data
        d.qpos[:] = self.qpos0
        d.qpos[self.qpos_index] = q
        mujoco.mj_kinematics(self.model, d)

    def distances(
        self, q: np.ndarray, within: float | None = None
    ) -> list[tuple[float, int, int, np.ndarray]]:
        """``(distance, hand geom, other geom, fromto)`` of every pair closer than ``within`` [m].

        ``fromto`` (6,) holds the nearest points, hand side first; a negative distance is
        a penetration depth.
        """
        self._pose(q)
        within = self.cutoff if within is None else within
        out = []
        for h, o in self.pairs:
            dist = mujoco.mj_geomDistance(self.model, self.data, h, o, self.cutoff, self._fromto)
            if dist < within:
                out.append((float(dist), h, o, self._fromto.copy()))
        return out

    def closest(self, q: np.ndarray) -> tuple[float, str, str]:
        """The smallest distance [m] and the two geoms' names (``cutoff`` and '' when none is closer)."""
        pairs = self.distances(q)
        if not pairs:
            return self.cutoff, "", ""
        dist, h, o, _ = min(pairs, key=lambda p: p[0])
        return dist, self.geom_name(h), self.geom_name(o)

    def rows(self, q: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
        """Clearance rows ``(A, b)``: ``A @ dq ≈ b`` moves each too-close pair apart to ``margin``.

        One row per pair closer than ``margin``: the separating direction times the
        Jacobian (Pinocchio joint order) of the hand geom's nearest point, and the missing
        distance ``margin − d``.
        """
        pairs = self.distances(q, within=margin)
        if not pairs:
            return np.zeros((0, self.qpos_index.size)), np.zeros(0)
        mujoco.mj_comPos(self.model, self.data)
        rows, need = [], []
        for dist, h, _, fromto in pairs:
            p_hand, p_other = fromto[:3], fromto[3:]
            gap = p_hand - p_other
            norm = np.linalg.norm(gap)
            if norm < 1e-9:
                continue
            normal = np.sign(dist if dist != 0 else 1.0) * gap / norm  # scenery -> hand, to separate
            mujoco.mj_jac(self.model, self.data, self._jacp, None, p_hand, int(self.model.geom_bodyid[h]))
            rows.append(normal @ self._jacp[:, self.dof_index])
            need.append(margin - dist)
        return np.array(rows).reshape(-1, self.qpos_index.size), np.array(need)


def solve_tip_ik(
    hand: HandModel,
    q_start: np.ndarray,
    targets: Mapping[str, np.ndarray],
    *,
    iterations: int = 400,
    damping: float = 1e-4,
    clearance: SceneryClearance | None = None,
    margin: float = 0.0,
    weight: float = 3.0,
    restarts: int = 8,
) -> tuple[np.ndarray, dict[str, float]]:
    """Move the fingers owning ``targets`` so their tip frames reach the target points.

    Args:
        hand: the hand model (its data buffer is used).
        q_start: initial configuration (nv,) [rad]; joints of other fingers stay as they are.
        targets: tip frame name → target position in the base frame (3,) [m].
        iterations: damped least-squares iterations.
        damping: Levenberg damping [m^2].
        clearance: when given, hand–scenery pairs closer than ``margin`` [m] add rows that
            push them apart.
        margin: the clearance the key pose keeps from the scenery [m] (0: none).
        weight: weight of the clearance rows against the tip rows.
        restarts: when the descent from ``q_start`` misses (residual or clearance), this many
            more descents from fixed pseudo-random postures of the moving fingers; the best
            one is kept if it is better by more than 0.5 mm.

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
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit

    def descend(q: np.ndarray) -> tuple[np.ndarray, dict[str, float], float]:
        for _ in range(iterations):
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            jac, err = [], []
            for tip, fid in frame_ids.items():
                err.append(np.asarray(targets[tip]) - data.oMf[fid].translation)
                jac.append(pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3])
            J = np.vstack(jac)
            e = np.concatenate(err)
            if clearance is not None and margin > 0.0:
                A, b = clearance.rows(q, margin)
                J, e = np.vstack([J, weight * A]), np.concatenate([e, weight * b])
            J[:, ~active] = 0.0
            dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(e.size), e)
            q = np.clip(q + 0.5 * dq, lower, upper)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        res = {
            tip: float(np.linalg.norm(np.asarray(targets[tip]) - data.oMf[fid].translation))
            for tip, fid in frame_ids.items()
        }
        short = 0.0
        if clearance is not None and margin > 0.0:
            short = max(0.0, margin - clearance.closest(q)[0])
        return q, res, max(res.values()) + short

    # From the previous pose first (posture continuity); a descent stuck at a joint limit is
    # retried from a few fixed pseudo-random postures of the moving fingers.
    q, residual, cost = descend(np.array(q_start, dtype=float))
    rng = np.random.default_rng(0)
    for _ in range(restarts if cost > 1e-4 else 0):
        trial = np.array(q_start, dtype=float)
        trial[active] = rng.uniform(lower[active], upper[active])
        q2, res2, cost2 = descend(trial)
        if cost2 < cost - 5e-4:
            q, residual, cost = q2, res2, cost2
        if cost < 1e-4:
            break
    hand._updated = False  # the data buffer no longer matches the last update()
    return q, residual


def resolve_keyframes(
    spec: ScenarioSpec,
    hand: HandModel,
    object_positions: Mapping[str, np.ndarray],
    clearance: SceneryClearance | None = None,
) -> tuple[np.ndarray, np.ndarray, dict[float, dict[str, float]]]:
    """Turn the scenario's keyframes into joint-space key poses.

    Args:
        spec: the scenario.
        hand: its hand model.
        object_positions: initial world position of each scenario object (3,) [m].
        clearance: the hand–scenery distance query; fingertip key poses then keep
            ``spec.clearance`` from the scenery.

    Returns:
        Times (K,), key poses (K, nv) and the IK residual per keyframe time and tip [m].

    Raises:
        ScenarioError: a fingertip target missed by more than ``spec.max_residual``
            (naming the task, the key pose and the residual).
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
            q, residuals[frame.t] = _ik_keyframe(spec, hand, frame, q, object_positions, clearance)
            worst = max(residuals[frame.t], key=residuals[frame.t].get)
            if residuals[frame.t][worst] > spec.max_residual:
                raise ScenarioError(
                    spec.path,
                    f"demonstrator.keyframes[t={frame.t:g}].tips.{worst}",
                    f"task {spec.name}: the IK cannot reach this key pose: {worst} stays "
                    f"{residuals[frame.t][worst] * 1000:.1f} mm from its target "
                    f"(max_residual {spec.max_residual * 1000:.1f} mm, "
                    f"clearance {spec.clearance * 1000:.1f} mm to the scenery)",
                )
        times.append(frame.t)
        poses.append(q)
    return np.array(times), np.array(poses), residuals


def _ik_keyframe(spec, hand, frame: Keyframe, q, object_positions, clearance):
    origin = np.zeros(3)
    if frame.relative_to is not None:
        origin = np.asarray(object_positions[frame.relative_to], dtype=float)
    targets = {tip: origin + np.asarray(offset) for tip, offset in frame.tips.items()}
    try:
        return solve_tip_ik(hand, q, targets, clearance=clearance, margin=spec.clearance)
    except UnknownNameError as exc:
        raise ScenarioError(spec.path, f"keyframe t={frame.t} tips", str(exc)) from None


def minimum_jerk_fraction(tau: float) -> float:
    """The minimum-jerk profile ``10τ³ − 15τ⁴ + 6τ⁵`` of ``τ`` clipped to [0, 1]."""
    tau = min(1.0, max(0.0, float(tau)))
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


def minimum_jerk(times: np.ndarray, poses: np.ndarray, t: float) -> np.ndarray:
    """Reference at time ``t`` [s] from key poses (K, nv), held before the first and after the last."""
    if t <= times[0]:
        return poses[0].copy()
    if t >= times[-1]:
        return poses[-1].copy()
    k = int(np.searchsorted(times, t, side="right")) - 1
    s = minimum_jerk_fraction((t - times[k]) / (times[k + 1] - times[k]))
    return poses[k] + (poses[k + 1] - poses[k]) * s


class Reference:
    """The clean demonstrator reference q_ref(t) (nv,) [rad].

    Calls give what :func:`minimum_jerk` gives, bit for bit, with the segment lookup and
    the profile on Python floats (the recorder and the scripted source call it often).
    """

    def __init__(self, times: np.ndarray, poses: np.ndarray):
        self.times, self.poses = np.asarray(times, float), np.asarray(poses, float)
        self._t = self.times.tolist()
        self._delta = self.poses[1:] - self.poses[:-1]  # poses[k + 1] − poses[k]

    def __call__(self, t: float) -> np.ndarray:
        """Reference at time ``t`` [s] (nv,) [rad]."""
        times = self._t
        if not times[0] < t < times[-1]:  # held (also a NaN t: minimum_jerk's branches)
            return minimum_jerk(self.times, self.poses, t)
        k = bisect.bisect_right(times, t) - 1
        s = minimum_jerk_fraction((t - times[k]) / (times[k + 1] - times[k]))
        return self.poses[k] + self._delta[k] * s
