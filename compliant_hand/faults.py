"""Fault injection: composable hooks around the target, the sensed state, the torque and the model.

Every fault is an :class:`~compliant_hand.rollout.PassThrough` subclass (an episode hook)
whose parameters appear in :meth:`params` and therefore in every result file. Hooks are
reset with a seed at the start of each episode, so a fault draws the same bursts, jumps
and noise for the same seed. They compose: ``run_episode(..., hooks=[Latency(0.1),
SensorNoise(0.005, 0.05)])``.

Target faults (what a camera/teleop stream does wrong)
    :class:`DroppedFrames` — bursts of 0.1–1 s without frames. ``mode="hold"`` (default):
    the stream stops updating and repeats the last target it had before the burst (what a
    teleop pipeline does when frames stop; the controller's watchdog sees a stale target).
    ``mode="nan"``: the stream marks the missing frames as NaN (the target filter rejects
    them and holds the last valid target). Both are in :data:`FAULTS`.
    :class:`NonFiniteFrames` — whole camera frames (or some joints of them) replaced by
    NaN or ±inf. :class:`TargetJumps` — teleop glitches: a random offset up to
    ``max_jump`` rad on a few joints for one frame. :class:`Latency` — a constant delay.
    :class:`Jitter` — a random delay redrawn every frame (frames may arrive out of order).

Sensing faults
    :class:`SensorNoise` (Gaussian on q and q̇), :class:`Quantisation` (encoder
    resolution), :class:`FrozenJoint` (one joint's reading sticks from ``t_start``).

Actuation faults
    :class:`TorqueSaturation` (the torque that reaches the plant is clipped at a fraction
    of the effort limit), :class:`DeadJoint` (one joint gets zero torque).

Model mismatch (the controller's Pinocchio model differs from the MuJoCo plant)
    :func:`scaled_inertia_hand` (every link's mass and rotational inertia scaled by
    ``1 ± scale``, the sign drawn per link from a seed), :func:`no_armature_hand`
    (rotor inertia missing from the model), :func:`unmodelled_friction` (a context
    manager that gives the plant's hand dofs a Coulomb ``frictionloss`` the model does not
    have, and restores the plant afterwards).

:data:`FAULTS` names the conditions the campaign (``compliant-hand faults``) runs.
"""

from __future__ import annotations

import bisect
import contextlib
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from compliant_hand.exceptions import InvalidParameterError, UnknownNameError
from compliant_hand.hand_model import HandModel
from compliant_hand.rollout import PassThrough

FRAME_RATE_HZ = 30.0  # the teleop camera rate the frame-based faults assume [Hz]


def _check(cond: bool, message: str) -> None:
    if not cond:
        raise InvalidParameterError(message)


def _frame(t: float, rate_hz: float) -> int:
    return int(math.floor(t * rate_hz + 1e-9))


# ---------------------------------------------------------------------- target faults
class DroppedFrames(PassThrough):
    """Bursts without camera frames.

    Burst starts follow a Poisson process (mean gap ``mean_gap`` s between the end of one
    burst and the start of the next, the first one after ``start`` s); burst lengths are
    uniform in ``[min_burst, max_burst]`` s.

    Args:
        mode: ``"hold"`` — the target stops updating (the value at the start of the burst
            is repeated); ``"nan"`` — the target is NaN throughout the burst.
    """

    name = "dropped_frames"

    def __init__(
        self,
        min_burst: float = 0.1,
        max_burst: float = 1.0,
        mean_gap: float = 1.0,
        mode: str = "hold",
        start: float = 0.2,
    ):
        _check(
            0 < min_burst <= max_burst, f"need 0 < min_burst <= max_burst [s], got {min_burst}, {max_burst}"
        )
        _check(mean_gap > 0, f"mean_gap must be > 0 [s], got {mean_gap}")
        _check(mode in ("hold", "nan"), f"mode must be 'hold' or 'nan', got {mode!r}")
        self.min_burst, self.max_burst, self.mean_gap = float(min_burst), float(max_burst), float(mean_gap)
        self.mode, self.start = mode, float(start)
        self.reset(0)

    def reset(self, seed: int) -> None:  # noqa: D102
        self._rng = np.random.default_rng(seed)
        self._starts: list[float] = []
        self._ends: list[float] = []
        self._next_start = self.start + float(self._rng.exponential(self.mean_gap))
        self._held: np.ndarray | None = None

    def bursts_until(self, t: float) -> list[tuple[float, float]]:
        """The (start, end) [s] of every burst that starts at or before ``t``."""
        while self._next_start <= t:
            end = self._next_start + float(self._rng.uniform(self.min_burst, self.max_burst))
            self._starts.append(self._next_start)
            self._ends.append(end)
            self._next_start = end + float(self._rng.exponential(self.mean_gap))
        k = bisect.bisect_right(self._starts, t)
        return list(zip(self._starts[:k], self._ends[:k], strict=True))

    def dropped(self, t: float) -> bool:
        """Whether time ``t`` lies inside a burst."""
        self.bursts_until(t)
        k = bisect.bisect_right(self._starts, t) - 1
        return k >= 0 and t < self._ends[k]

    def target(self, t: float, q_des: np.ndarray) -> np.ndarray:  # noqa: D102
        if not self.dropped(t):
            self._held = np.array(q_des, dtype=float)
            return q_des
        if self.mode == "nan":
            return np.full_like(np.asarray(q_des, dtype=float), np.nan)
        return q_des.copy() if self._held is None else self._held.copy()

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {
            "name": self.name,
            "mode": self.mode,
            "min_burst": self.min_burst,
            "max_burst": self.max_burst,
            "mean_gap": self.mean_gap,
            "start": self.start,
        }


class NonFiniteFrames(PassThrough):
    """Camera frames whose target is NaN or ±inf.

    Each frame (``rate_hz``) is corrupted with probability ``prob``; a corrupted frame
    has ``value`` (``"nan"``, ``"inf"``: +inf or −inf at random, or ``"mixed"``) on every
    joint (``joints="all"``) or on a random subset (``joints="some"``, each joint with
    probability ½).
    """

    name = "nonfinite_frames"

    def __init__(
        self, prob: float = 0.1, value: str = "nan", joints: str = "all", rate_hz: float = FRAME_RATE_HZ
    ):
        _check(0 <= prob <= 1, f"prob must be in [0, 1], got {prob}")
        _check(value in ("nan", "inf", "mixed"), f"value must be 'nan', 'inf' or 'mixed', got {value!r}")
        _check(joints in ("all", "some"), f"joints must be 'all' or 'some', got {joints!r}")
        _check(rate_hz > 0, f"rate_hz must be > 0, got {rate_hz}")
        self.prob, self.value, self.joints, self.rate_hz = float(prob), value, joints, float(rate_hz)
        self.reset(0)

    def reset(self, seed: int) -> None:  # noqa: D102
        self._rng = np.random.default_rng(seed)
        self._frame: int | None = None
        self._mask: np.ndarray | None = None
        self._values: np.ndarray | None = None

    def target(self, t: float, q_des: np.ndarray) -> np.ndarray:  # noqa: D102
        q_des = np.asarray(q_des, dtype=float)
        frame = _frame(t, self.rate_hz)
        if frame != self._frame:
            self._frame = frame
            n = q_des.size
            self._mask = None
            if self._rng.random() < self.prob:
                mask = np.ones(n, bool) if self.joints == "all" else self._rng.random(n) < 0.5
                signs = np.where(self._rng.random(n) < 0.5, -1.0, 1.0)
                kind = self.value if self.value != "mixed" else ("nan" if self._rng.random() < 0.5 else "inf")
                self._values = np.full(n, np.nan) if kind == "nan" else signs * np.inf
                self._mask = mask
        if self._mask is None:
            return q_des
        assert self._values is not None  # set together with _mask
        return np.where(self._mask, self._values, q_des)

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {
            "name": self.name,
            "prob": self.prob,
            "value": self.value,
            "joints": self.joints,
            "rate_hz": self.rate_hz,
        }


class TargetJumps(PassThrough):
    """Teleop glitches: random offsets up to ``max_jump`` rad on a few joints.

    At random times (``rate`` per second, Poisson) ``n_joints`` random joints get an
    offset uniform in ``[-max_jump, max_jump]`` rad for ``duration`` s.
    """

    name = "target_jumps"

    def __init__(
        self,
        max_jump: float = 1.0,
        rate: float = 1.0,
        duration: float = 1.0 / FRAME_RATE_HZ,
        n_joints: int = 3,
    ):
        _check(max_jump >= 0, f"max_jump must be >= 0 [rad], got {max_jump}")
        _check(rate > 0 and duration > 0, f"rate [1/s] and duration [s] must be > 0, got {rate}, {duration}")
        _check(n_joints >= 1, f"n_joints must be >= 1, got {n_joints}")
        self.max_jump, self.rate, self.duration, self.n_joints = (
            float(max_jump),
            float(rate),
            float(duration),
            int(n_joints),
        )
        self.reset(0)

    def reset(self, seed: int) -> None:  # noqa: D102
        self._rng = np.random.default_rng(seed)
        self._next = float(self._rng.exponential(1.0 / self.rate))
        self._until = -1.0
        self._offset: np.ndarray | None = None

    def target(self, t: float, q_des: np.ndarray) -> np.ndarray:  # noqa: D102
        q_des = np.asarray(q_des, dtype=float)
        if t >= self._next:
            n = q_des.size
            offset = np.zeros(n)
            idx = self._rng.choice(n, size=min(self.n_joints, n), replace=False)
            offset[idx] = self._rng.uniform(-self.max_jump, self.max_jump, idx.size)
            self._offset, self._until = offset, t + self.duration
            self._next = t + self.duration + float(self._rng.exponential(1.0 / self.rate))
        if t < self._until and self._offset is not None:
            return q_des + self._offset
        return q_des

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {
            "name": self.name,
            "max_jump": self.max_jump,
            "rate": self.rate,
            "duration": self.duration,
            "n_joints": self.n_joints,
        }


class _Delayed(PassThrough):
    """A buffer of past targets: ``_at(t - d)`` is the latest target received at or before t - d."""

    def reset(self, seed: int) -> None:  # noqa: D102
        self._times: list[float] = []
        self._values: list[np.ndarray] = []

    def _push(self, t: float, q_des: np.ndarray) -> None:
        self._times.append(t)
        self._values.append(np.array(q_des, dtype=float))

    def _at(self, t: float) -> np.ndarray:
        k = int(np.searchsorted(self._times, t + 1e-12, side="right")) - 1
        return self._values[max(k, 0)].copy()  # before the first sample: the first target


class Latency(_Delayed):
    """The target arrives ``delay`` s late (before that, the first target is repeated)."""

    name = "latency"

    def __init__(self, delay: float = 0.1):
        _check(delay >= 0, f"delay must be >= 0 [s], got {delay}")
        self.delay = float(delay)
        self.reset(0)

    def target(self, t: float, q_des: np.ndarray) -> np.ndarray:  # noqa: D102
        self._push(t, q_des)
        # drop samples that can never be read again (keep memory bounded on long runs)
        if len(self._times) > 4096 and self._times[2048] < t - self.delay:
            del self._times[:2048], self._values[:2048]
        return self._at(t - self.delay)

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "delay": self.delay}


class Jitter(_Delayed):
    """A random delay, uniform in ``[0, max_delay]`` s, redrawn every frame (``rate_hz``)."""

    name = "jitter"

    def __init__(self, max_delay: float = 0.05, rate_hz: float = FRAME_RATE_HZ):
        _check(
            max_delay >= 0 and rate_hz > 0,
            f"need max_delay >= 0 [s], rate_hz > 0, got {max_delay}, {rate_hz}",
        )
        self.max_delay, self.rate_hz = float(max_delay), float(rate_hz)
        self.reset(0)

    def reset(self, seed: int) -> None:  # noqa: D102
        super().reset(seed)
        self._rng = np.random.default_rng(seed)
        self._frame: int | None = None
        self.delay = 0.0

    def target(self, t: float, q_des: np.ndarray) -> np.ndarray:  # noqa: D102
        self._push(t, q_des)
        frame = _frame(t, self.rate_hz)
        if frame != self._frame:
            self._frame = frame
            self.delay = float(self._rng.uniform(0.0, self.max_delay))
        if len(self._times) > 4096 and self._times[2048] < t - self.max_delay:
            del self._times[:2048], self._values[:2048]
        return self._at(t - self.delay)

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "max_delay": self.max_delay, "rate_hz": self.rate_hz}


# ---------------------------------------------------------------------- sensing faults
class SensorNoise(PassThrough):
    """Gaussian noise on the measured q (std ``q_std`` rad) and q̇ (``v_std`` rad/s), every step."""

    name = "sensor_noise"

    def __init__(self, q_std: float = 0.005, v_std: float = 0.05):
        _check(q_std >= 0 and v_std >= 0, f"noise std must be >= 0, got {q_std}, {v_std}")
        self.q_std, self.v_std = float(q_std), float(v_std)
        self.reset(0)

    def reset(self, seed: int) -> None:  # noqa: D102
        self._rng = np.random.default_rng(seed)

    def sense(self, t, q, v):  # noqa: D102
        n = q.size
        return q + self._rng.normal(0.0, self.q_std, n), v + self._rng.normal(0.0, self.v_std, n)

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "q_std": self.q_std, "v_std": self.v_std}


class Quantisation(PassThrough):
    """Encoder resolution: q rounded to a multiple of ``resolution`` rad.

    The default is 12 bit per turn; q̇ is rounded to ``v_resolution`` rad/s when given
    (default: q̇ untouched).
    """

    name = "quantisation"

    def __init__(self, resolution: float = 2 * math.pi / 4096, v_resolution: float | None = None):
        _check(resolution > 0, f"resolution must be > 0 [rad], got {resolution}")
        _check(
            v_resolution is None or v_resolution > 0, f"v_resolution must be > 0 or None, got {v_resolution}"
        )
        self.resolution, self.v_resolution = float(resolution), v_resolution

    def sense(self, t, q, v):  # noqa: D102
        q = np.round(q / self.resolution) * self.resolution
        if self.v_resolution is not None:
            v = np.round(v / self.v_resolution) * self.v_resolution
        return q, v

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "resolution": self.resolution, "v_resolution": self.v_resolution}


class FrozenJoint(PassThrough):
    """Joint ``index``'s reading sticks from ``t_start`` s on: q holds its value then, q̇ reads 0."""

    name = "frozen_joint"

    def __init__(self, index: int, t_start: float = 0.5, joint_name: str | None = None):
        _check(index >= 0, f"index must be >= 0, got {index}")
        self.index, self.t_start, self.joint_name = int(index), float(t_start), joint_name
        self.reset(0)

    def reset(self, seed: int) -> None:  # noqa: D102
        self._value: float | None = None

    def sense(self, t, q, v):  # noqa: D102
        if t < self.t_start:
            return q, v
        if self._value is None:
            self._value = float(q[self.index])
        q, v = q.copy(), v.copy()
        q[self.index] = self._value
        v[self.index] = 0.0
        return q, v

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "index": self.index, "joint": self.joint_name, "t_start": self.t_start}


# ---------------------------------------------------------------------- actuation faults
class TorqueSaturation(PassThrough):
    """The motors deliver at most ``fraction`` × ``effort_limit`` (per joint) [N m]."""

    name = "torque_saturation"

    def __init__(self, effort_limit: Sequence[float] | np.ndarray, fraction: float = 0.5):
        _check(0 <= fraction <= 1, f"fraction must be in [0, 1], got {fraction}")
        self.effort_limit = np.asarray(effort_limit, dtype=float)
        self.fraction = float(fraction)
        self._limit = self.fraction * self.effort_limit

    def actuate(self, t, tau):  # noqa: D102
        return np.clip(tau, -self._limit, self._limit)

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "fraction": self.fraction}


class DeadJoint(PassThrough):
    """Joint ``index`` gets zero torque (a dead motor or a snapped tendon)."""

    name = "dead_joint"

    def __init__(self, index: int, joint_name: str | None = None):
        _check(index >= 0, f"index must be >= 0, got {index}")
        self.index, self.joint_name = int(index), joint_name

    def actuate(self, t, tau):  # noqa: D102
        tau = np.array(tau, dtype=float)
        tau[self.index] = 0.0
        return tau

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "index": self.index, "joint": self.joint_name}


# ---------------------------------------------------------------------- model mismatch
def copy_hand(hand: HandModel, model: pin.Model | None = None, name: str | None = None) -> HandModel:
    """A :class:`HandModel` on a copy of ``hand``'s Pinocchio model (same joints, tips, gravity)."""
    out = HandModel.from_pinocchio(
        pin.Model(hand.model if model is None else model),
        tip_frames=hand.tip_frames,
        source=hand.source,
        name=name or hand.name,
    )
    out.collision_exclude = list(hand.collision_exclude)
    out.coupled_pairs = list(hand.coupled_pairs)
    return out


def inertia_scales(hand: HandModel, scale: float, seed: int) -> np.ndarray:
    """Per-link factors ``1 ± scale``, the sign drawn per link from ``seed``.

    Indexed by Pinocchio joint/body id; entry 0 (the universe) stays 1.
    """
    _check(0 <= scale < 1, f"scale must be in [0, 1), got {scale}")
    rng = np.random.default_rng(seed)
    n = hand.model.njoints
    factors = 1.0 + scale * np.where(rng.random(n) < 0.5, -1.0, 1.0)
    factors[0] = 1.0
    return factors


def scaled_inertia_hand(hand: HandModel, scale: float, seed: int) -> HandModel:
    """The controller's model with each link's mass and rotational inertia scaled by ``1 ± scale``.

    The centre of mass of each link stays where it is; the sign of the error is drawn per
    link from ``seed``. Joints, limits, armature and gravity are unchanged, so a
    controller built on the result drives the same plant with a wrong model.
    """
    factors = inertia_scales(hand, scale, seed)
    model = pin.Model(hand.model)
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        model.inertias[i] = pin.Inertia(
            inertia.mass * factors[i], inertia.lever.copy(), inertia.inertia * factors[i]
        )
    return copy_hand(hand, model, name=f"{hand.name}_inertia_pm{round(scale * 100)}")


def no_armature_hand(hand: HandModel) -> HandModel:
    """The controller's model without rotor inertia (the plant keeps its armature)."""
    out = copy_hand(hand, name=f"{hand.name}_no_armature")
    out.set_armature(0.0)
    return out


@contextlib.contextmanager
def unmodelled_friction(sim, frictionloss: float | Sequence[float] | np.ndarray) -> Iterator[np.ndarray]:
    """Give the plant's hand dofs a Coulomb friction loss [N m] the controller's model lacks.

    Sets ``sim.model.dof_frictionloss`` for the hand's dofs (Pinocchio order, scalar or
    (nv,)) for the duration of the ``with`` block and restores the previous values after
    (also on an exception). Yields the values set.
    """
    idx = sim.joint_map.dof_index
    value = np.broadcast_to(np.asarray(frictionloss, dtype=float), (len(idx),)).copy()
    _check(
        bool(np.isfinite(value).all() and (value >= 0).all()),
        f"frictionloss must be finite and >= 0, got {value}",
    )
    saved = sim.model.dof_frictionloss.copy()
    sim.model.dof_frictionloss[idx] = value
    try:
        yield value
    finally:
        sim.model.dof_frictionloss[:] = saved


# ---------------------------------------------------------------------- the registry
def fault_joint(task) -> int:
    """The joint the single-joint faults hit.

    rh_FFJ3 (first finger, proximal flexion), which every registered task moves; else the
    first joint the task moves.
    """
    hand = task.hand
    idx = hand.joint_index("rh_FFJ3") if "rh_FFJ3" in hand.joint_names else -1
    if idx < 0 or not task.perturbed_joints[idx]:
        idx = int(np.flatnonzero(task.perturbed_joints)[0])
    return idx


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
        plant_friction: ``task -> frictionloss (nv,)`` applied to the plant during the episode
            (``None``: the plant is unchanged).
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
            "rh_FFJ3 reading frozen from t = 0.5 s",
            lambda task: _single(task, FrozenJoint, t_start=0.5),
        ),
        FaultCondition(
            "saturation_50pct",
            "actuation",
            "torque clipped at 50% of the effort limit",
            lambda task: [TorqueSaturation(task.hand.effort_limit, 0.5)],
        ),
        FaultCondition(
            "dead_joint", "actuation", "rh_FFJ3 gets zero torque", lambda task: _single(task, DeadJoint)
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


__all__ = [
    "FAULTS",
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
    "get_fault",
    "inertia_scales",
    "no_armature_hand",
    "scaled_inertia_hand",
    "unmodelled_friction",
]
