"""Target faults: what a camera/teleop stream does wrong to the target the controller receives.

:class:`DroppedFrames` — bursts of 0.1–1 s without frames. ``mode="hold"`` (default): the
stream stops updating and repeats the last target it had before the burst (what a teleop
pipeline does when frames stop; the controller's watchdog sees a stale target).
``mode="nan"``: the stream marks the missing frames as NaN (the target filter rejects them
and holds the last valid target). Both are in :data:`compliant_hand.faults.FAULTS`.

:class:`NonFiniteFrames` — whole camera frames (or some joints of them) replaced by NaN or
±inf. :class:`TargetJumps` — teleop glitches: a random offset up to ``max_jump`` rad on a
few joints for one frame. :class:`Latency` — a constant delay. :class:`Jitter` — a random
delay redrawn every frame (frames may arrive out of order).

Every hook here overrides only :meth:`~compliant_hand.hooks.PassThrough.target`; targets
are (nv,) arrays [rad], times [s].
"""

from __future__ import annotations

import bisect
import math
from typing import Any

import numpy as np

from compliant_hand.faults._common import check as _check
from compliant_hand.hooks import PassThrough

FRAME_RATE_HZ = 30.0  # the teleop camera rate the frame-based faults assume [Hz]


def _frame(t: float, rate_hz: float) -> int:
    """The index of the camera frame (at ``rate_hz`` [Hz]) that time ``t`` [s] falls in."""
    return int(math.floor(t * rate_hz + 1e-9))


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
