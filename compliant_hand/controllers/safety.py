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

from compliant_hand.controllers import layout as L
from compliant_hand.exceptions import InvalidParameterError, InvalidStateError
from compliant_hand.hand_model.jit import load_kernels

_F64 = np.dtype(np.float64)
#: Rows of ``TargetFilter._buf`` (indices: :mod:`~compliant_hand.controllers.layout` ``F_*``).
FILTER_ROW_NAMES = ("lower", "upper", "max_velocity", "step", "valid", "target", "raw_last")
_LO, _HI, _VMAX, _STEP, _VALID, _TARGET, _RAW = (
    L.F_LO,
    L.F_HI,
    L.F_VMAX,
    L.F_STEP,
    L.F_VALID,
    L.F_TARGET,
    L.F_RAW,
)
_SINCE, _STEP_DT = L.FS_SINCE, L.FS_STEP_DT
_HAVE_VALID, _HAVE_TARGET, _HAVE_RAW = L.ST_HAVE_VALID, L.ST_HAVE_TARGET, L.ST_HAVE_RAW
_STALE, _RATE_LIMITED, _HAS_STALE, _COUNT = L.ST_STALE, L.ST_RATE_LIMITED, L.ST_HAS_STALE, L.ST_COUNT
_C_STEPS, _C_NONFINITE, _C_CLIPPED, _C_RATE = L.C_STEPS, L.C_NONFINITE, L.C_CLIPPED, L.C_RATE
_C_STALE_STEPS, _C_STALE_EVENTS, _C_NONFINITE_VELOCITY = (
    L.C_STALE_STEPS,
    L.C_STALE_EVENTS,
    L.C_NONFINITE_VELOCITY,
)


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

    The state lives in preallocated buffers updated in place (rows :data:`FILTER_ROW_NAMES` of
    ``_buf``), so the numpy step (:meth:`_filter_numpy`, the reference) and the compiled
    one (:mod:`~compliant_hand.controllers.kernels`) share it.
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
        lower = _per_joint(lower, self.nv, "lower", -math.inf)
        upper = _per_joint(upper, self.nv, "upper", math.inf)
        if (lower > upper).any():
            raise InvalidParameterError("lower joint limits must not exceed upper ones")
        vmax = _per_joint(max_velocity, self.nv, "max_velocity", math.inf)
        vmax[~(vmax > 0)] = np.inf
        if stale_after is not None and not (math.isfinite(stale_after) and stale_after > 0):
            raise InvalidParameterError(f"stale_after must be > 0 [s] or None, got {stale_after!r}")
        self.stale_after = None if stale_after is None else float(stale_after)
        self._buf = np.zeros((L.FILTER_ROWS, self.nv))
        self._buf[_LO], self._buf[_HI], self._buf[_VMAX] = lower, upper, vmax
        self.lower, self.upper, self.max_velocity = self._buf[_LO], self._buf[_HI], self._buf[_VMAX]
        self._fs = np.array([0.0, math.inf if stale_after is None else self.stale_after, math.nan])
        self._st = np.zeros(L.FILTER_INTS, dtype=np.int64)  # flags, then the counters
        self._st[_RATE_LIMITED] = bool(np.isfinite(vmax).any())
        self._st[_HAS_STALE] = stale_after is not None
        self._finite = np.empty(self.nv, dtype=bool)  # scratch for the finiteness test
        self._kernels = load_kernels("compliant_hand.controllers.kernels")
        self.reset()

    def reset(self, q0: npt.ArrayLike | None = None) -> None:
        """Forget the history; hold ``q0`` (clipped to the limits) as the current target."""
        st = self._st
        st[_COUNT:] = 0
        st[_HAVE_VALID] = st[_HAVE_TARGET] = st[_HAVE_RAW] = st[_STALE] = 0
        self._fs[_SINCE] = 0.0
        if q0 is not None:
            q0_arr = np.clip(np.asarray(q0, dtype=float).reshape(self.nv), self.lower, self.upper)
            self._buf[_TARGET] = q0_arr
            self._buf[_VALID] = q0_arr
            st[_HAVE_VALID] = st[_HAVE_TARGET] = 1

    def _rehome(self, buf: np.ndarray, fs: np.ndarray, st: np.ndarray) -> None:
        """Move the state into the given views (a controller's packed buffers); values kept."""
        buf[:], fs[:], st[:] = self._buf, self._fs, self._st
        self._buf, self._fs, self._st = buf, fs, st
        self.lower, self.upper, self.max_velocity = buf[_LO], buf[_HI], buf[_VMAX]

    @property
    def stale(self) -> bool:
        """Whether no new target arrived for ``stale_after`` seconds."""
        return bool(self._st[_STALE])

    @property
    def target(self) -> np.ndarray | None:
        """The last filtered target (nv,) [rad] (``None`` before the first target/reset)."""
        return self._buf[_TARGET].copy() if self._st[_HAVE_TARGET] else None

    def counters(self) -> dict[str, int]:
        """Intervention counts since the last reset."""
        return dict(zip(self.COUNTERS, self._st[_COUNT:].tolist(), strict=True))

    def filter(self, q_des: npt.ArrayLike, dt: float, fresh: bool | None = None) -> np.ndarray:
        """Filtered target for this step (nv,) [rad] (a new array).

        Args:
            q_des: raw target (nv,) [rad]; may contain NaN/inf entries.
            dt: time since the previous call [s] (>= 0; at 0 a rate-limited joint's target
                stays where it is, an unlimited one follows ``q_des``).
            fresh: whether this is a new target (``None``: decide by comparison).

        Raises:
            InvalidStateError: ``q_des`` has the wrong shape or is not numeric.
            InvalidParameterError: ``dt`` negative, infinite or NaN.
        """
        if not (0.0 <= dt < math.inf):  # also rejects NaN
            raise InvalidParameterError(f"TargetFilter: dt must be finite and >= 0 [s], got {dt!r}")
        raw = self._numeric(q_des, "q_des")
        out = np.empty(self.nv)
        if self._kernels is None:
            self._filter_numpy(raw, dt, fresh, out)
        else:
            code = -1 if fresh is None else int(bool(fresh))
            self._kernels.filter_into(raw, dt, code, self._buf, self._fs, self._st, out)
        return out

    def _filter_numpy(self, raw: np.ndarray, dt: float, fresh: bool | None, out: np.ndarray) -> None:
        """The reference step: ``raw`` checked by :meth:`_numeric`, the result written to ``out``."""
        st, buf = self._st, self._buf
        st[_C_STEPS] += 1
        nfin = np.count_nonzero(np.isfinite(raw, out=self._finite))
        all_finite = nfin == self.nv
        if not st[_HAVE_VALID]:  # first target without reset: start from the limits' midpoint (or 0)
            mid = 0.5 * (self.lower + self.upper)
            buf[_VALID] = np.clip(np.where(np.isfinite(mid), mid, 0.0), self.lower, self.upper)
            st[_HAVE_VALID], st[_HAVE_TARGET] = 1, 0
        if all_finite:
            valid = raw
        else:
            st[_C_NONFINITE] += self.nv - nfin
            valid = np.where(self._finite, raw, buf[_VALID])
        clipped = np.maximum(valid, self.lower)
        np.minimum(clipped, self.upper, out=clipped)  # a new array: never aliases the caller's
        n_clip = int(np.count_nonzero(clipped != valid))
        if n_clip:
            st[_C_CLIPPED] += n_clip
        buf[_VALID] = clipped
        # staleness watchdog
        if fresh is None:
            fresh = all_finite and (not st[_HAVE_RAW] or bool((raw != buf[_RAW]).any()))
        if all_finite:
            buf[_RAW] = raw
            st[_HAVE_RAW] = 1
        if fresh:
            self._fs[_SINCE] = 0.0
            st[_STALE] = 0
        else:
            self._fs[_SINCE] += dt
            if self.stale_after is not None and self._fs[_SINCE] >= self.stale_after:
                if not st[_STALE]:
                    st[_C_STALE_EVENTS] += 1
                st[_STALE] = 1
        if st[_STALE]:
            st[_C_STALE_STEPS] += 1
        # rate limit from the previous filtered target
        if not st[_HAVE_TARGET] or not st[_RATE_LIMITED]:
            out[:] = clipped
        else:
            prev, step = buf[_TARGET], buf[_STEP]
            if dt != self._fs[_STEP_DT]:  # vmax·dt; inf for an unlimited joint (at dt = 0 too, not NaN)
                limited = np.isfinite(self.max_velocity)
                np.multiply(self.max_velocity, dt, out=step, where=limited)
                np.copyto(step, np.inf, where=~limited)
                self._fs[_STEP_DT] = dt
            lo = prev - step
            np.maximum(clipped, lo, out=out)
            np.add(prev, step, out=lo)
            np.minimum(out, lo, out=out)
            n_rate = int(np.count_nonzero(out != clipped))
            if n_rate:
                st[_C_RATE] += n_rate
        buf[_TARGET] = out
        st[_HAVE_TARGET] = 1

    def _numeric(self, value: npt.ArrayLike, name: str) -> np.ndarray:
        """``value`` as a float64 (nv,) array; non-finite entries are allowed (the filter handles them)."""
        if type(value) is np.ndarray and value.dtype is _F64 and value.shape == (self.nv,):
            return value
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
            self._st[_C_NONFINITE_VELOCITY] += int(self.nv - np.count_nonzero(finite))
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
