"""Safety layer shared by every controller: target filtering and torque saturation.

* :class:`TargetFilter` sits between the target source (TeachNet, a script, a log) and
  the control law. Per joint it rejects non-finite targets (holds the last valid one),
  clips targets to the joint limits, limits how fast the filtered target may move, and
  runs a staleness watchdog (no new target for ``stale_after`` seconds).
* :func:`saturate` clips a torque to the effort limits and reports which joints hit them.

Both count every intervention; :meth:`TargetFilter.counters` reports them.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from compliant_hand.exceptions import InvalidParameterError, InvalidStateError


def per_joint(
    value: npt.ArrayLike, nv: int, name: str, *, nonneg: bool = True, allow_inf: bool = False
) -> np.ndarray:
    """A scalar or (nv,) parameter as a float64 (nv,) array, validated.

    Raises:
        InvalidParameterError: wrong shape, NaN, negative (with ``nonneg``) or infinite
            (unless ``allow_inf``).
    """
    arr = np.asarray(value, dtype=float)
    try:
        arr = np.broadcast_to(arr, (nv,)).copy()
    except ValueError:
        raise InvalidParameterError(
            f"{name} must be a scalar or an array of shape ({nv},), got shape {arr.shape}"
        ) from None
    if np.isnan(arr).any() or (not allow_inf and np.isinf(arr).any()):
        raise InvalidParameterError(f"{name} must be finite, got {arr.tolist()}")
    if nonneg and (arr < 0).any():
        raise InvalidParameterError(f"{name} must be >= 0, got {arr.tolist()}")
    return arr


def _per_joint(value: npt.ArrayLike | None, nv: int, name: str, default: float) -> np.ndarray:
    """Like :func:`per_joint` but ±inf allowed (no limit), any sign, and a default for None."""
    if value is None:
        return np.full(nv, float(default))
    return per_joint(value, nv, name, nonneg=False, allow_inf=True)


class TargetFilter:
    """Make any joint target safe to track.

    Args:
        nv: number of joints.
        lower: lower joint limits (nv,) [rad] (targets below are clipped); ``-inf`` = none.
        upper: upper joint limits (nv,) [rad].
        max_velocity: how fast the *filtered* target may move, per joint [rad/s], scalar
            or (nv,); ``inf`` (or a non-positive value) disables rate limiting for a joint.
        stale_after: the watchdog timeout [s]: when no new target arrived for this long
            the filter reports ``stale`` (and keeps holding the last valid target, which it
            does anyway); ``None`` disables the watchdog.

    A target counts as *new* when the caller says so (``fresh=True``), or, with
    ``fresh=None``, when it is finite and differs from the previous raw target. A
    constant scripted target therefore becomes "stale" after ``stale_after`` seconds,
    which is harmless unless the controller ramps its gains down on staleness.

    Counters (all ints, since the last :meth:`reset`): ``steps``; ``nonfinite`` (joint
    entries rejected as NaN/inf); ``clipped`` (entries clipped to the joint limits);
    ``rate_limited`` (entries slowed by the velocity limit); ``stale_steps`` (steps while
    stale); ``stale_events`` (transitions to stale); ``nonfinite_velocity`` (v_des entries
    replaced by 0).
    """

    COUNTERS = (
        "steps",
        "nonfinite",
        "clipped",
        "rate_limited",
        "stale_steps",
        "stale_events",
        "nonfinite_velocity",
    )

    def __init__(
        self,
        nv: int,
        lower: npt.ArrayLike | None = None,
        upper: npt.ArrayLike | None = None,
        max_velocity: npt.ArrayLike | None = None,
        stale_after: float | None = 0.5,
    ):
        self.nv = int(nv)
        self.lower = _per_joint(lower, self.nv, "lower", -math.inf)
        self.upper = _per_joint(upper, self.nv, "upper", math.inf)
        if (self.lower > self.upper).any():
            raise InvalidParameterError("lower joint limits must not exceed upper ones")
        vmax = _per_joint(max_velocity, self.nv, "max_velocity", math.inf)
        vmax[~(vmax > 0)] = np.inf
        self.max_velocity = vmax
        self._rate_limited = bool(np.isfinite(vmax).any())
        if stale_after is not None and not (math.isfinite(stale_after) and stale_after > 0):
            raise InvalidParameterError(f"stale_after must be > 0 [s] or None, got {stale_after!r}")
        self.stale_after = None if stale_after is None else float(stale_after)
        self._target: np.ndarray | None = None
        self._step_dt: float | None = None
        self._zeros = np.zeros(self.nv)
        self._finite = np.empty(self.nv, dtype=bool)  # scratch for the finiteness test
        self.reset()

    def reset(self, q0: npt.ArrayLike | None = None) -> None:
        """Forget the history; hold ``q0`` (clipped to the limits) as the current target."""
        self._counts = dict.fromkeys(self.COUNTERS, 0)
        self._raw_last: np.ndarray | None = None
        self._since_new = 0.0
        self.stale = False
        if q0 is None:
            self._target = None
            self._valid: np.ndarray | None = None
        else:
            q0_arr = np.clip(np.asarray(q0, dtype=float).reshape(self.nv), self.lower, self.upper)
            self._target = q0_arr.copy()
            self._valid = q0_arr.copy()

    @property
    def target(self) -> np.ndarray | None:
        """The last filtered target (nv,) [rad] (``None`` before the first target/reset)."""
        return None if self._target is None else self._target.copy()

    def counters(self) -> dict[str, int]:
        """Intervention counts since the last reset."""
        return dict(self._counts)

    def filter(self, q_des: npt.ArrayLike, dt: float, fresh: bool | None = None) -> np.ndarray:
        """Filtered target for this step (nv,) [rad] (a new array).

        Args:
            q_des: raw target (nv,) [rad]; may contain NaN/inf entries.
            dt: time since the previous call [s] (> 0).
            fresh: whether this is a new target (``None``: decide by comparison).

        Raises:
            InvalidStateError: ``q_des`` has the wrong shape or is not numeric.
        """
        if not (0.0 <= dt < math.inf):  # also rejects NaN
            raise InvalidParameterError(f"TargetFilter: dt must be finite and >= 0 [s], got {dt!r}")
        raw = self._numeric(q_des, "q_des")
        c = self._counts
        c["steps"] += 1
        all_finite = np.count_nonzero(np.isfinite(raw, out=self._finite)) == self.nv
        if self._valid is None:  # first target without reset: start from the limits' midpoint (or 0)
            mid = 0.5 * (self.lower + self.upper)
            self._valid = np.clip(np.where(np.isfinite(mid), mid, 0.0), self.lower, self.upper)
            self._target = None
        if all_finite:
            valid = raw
        else:
            finite = np.isfinite(raw)
            c["nonfinite"] += int(self.nv - np.count_nonzero(finite))
            valid = np.where(finite, raw, self._valid)
        clipped = np.maximum(valid, self.lower)
        np.minimum(clipped, self.upper, out=clipped)  # a new array: never aliases the caller's
        n_clip = int(np.count_nonzero(clipped != valid))
        if n_clip:
            c["clipped"] += n_clip
        self._valid = clipped
        # staleness watchdog
        if fresh is None:
            last = self._raw_last
            fresh = all_finite and (last is None or bool((raw != last).any()))
        if all_finite:
            self._raw_last = raw.copy()
        if fresh:
            self._since_new = 0.0
            self.stale = False
        else:
            self._since_new += dt
            if self.stale_after is not None and self._since_new >= self.stale_after:
                if not self.stale:
                    c["stale_events"] += 1
                self.stale = True
        if self.stale:
            c["stale_steps"] += 1
        # rate limit from the previous filtered target
        prev = self._target
        if prev is None or not self._rate_limited:
            out = clipped
        else:
            if dt != self._step_dt:
                self._step = self.max_velocity * dt
                self._step_dt = dt
            lo = prev - self._step
            out = np.maximum(clipped, lo)
            np.add(prev, self._step, out=lo)
            np.minimum(out, lo, out=out)
            n_rate = int(np.count_nonzero(out != clipped))
            if n_rate:
                c["rate_limited"] += n_rate
        self._target = out
        return out.copy()

    def _numeric(self, value: npt.ArrayLike, name: str) -> np.ndarray:
        """``value`` as a float64 (nv,) array; non-finite entries are allowed (the filter handles them)."""
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidStateError(f"{name} must be a numeric array of size {self.nv}: {exc}") from None
        if arr.shape != (self.nv,):
            raise InvalidStateError(f"{name} must have shape ({self.nv},), got shape {arr.shape}")
        return arr

    def filter_velocity(self, v_des: npt.ArrayLike | None) -> np.ndarray | None:
        """Desired velocity with non-finite entries replaced by 0 (counted); ``None`` stays ``None``."""
        if v_des is None:
            return None
        arr = self._numeric(v_des, "v_des")
        finite = np.isfinite(arr)
        if not finite.all():
            self._counts["nonfinite_velocity"] += int(self.nv - np.count_nonzero(finite))
            arr = np.where(finite, arr, 0.0)
        return arr

    def params(self) -> dict:
        """JSON-serialisable description (inf written as None)."""

        def lst(a: np.ndarray) -> list:
            return [float(x) if math.isfinite(x) else None for x in a]

        return {
            "lower": lst(self.lower),
            "upper": lst(self.upper),
            "max_velocity": lst(self.max_velocity),
            "stale_after": self.stale_after,
        }


def saturate(tau: np.ndarray, limit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Clip ``tau`` to ``[-limit, limit]`` per joint [N m].

    Returns:
        The clipped torque (new array) and the boolean mask of saturated joints.
    """
    out = np.clip(tau, -limit, limit)
    return out, out != tau
