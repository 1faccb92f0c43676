"""SensorWatchdog: flag joint readings that cannot be true, and take the gains off them.

Two symptoms, per joint, from the measured q and the torque this controller commanded on
the previous step:

* **frozen**: the reading has not changed (bit-identical, or by at most ``noise_floor``
  [rad]) for ``frozen_time`` seconds while the commanded torque stayed at or above
  ``frozen_torque`` × the effort limit: a joint driven that hard moves, unless its encoder
  is stuck (or it presses on something without any measurable motion);
* **jump**: the reading moved by more than ``velocity_limit·dt + jump_margin`` in one step,
  faster than the joint can move (``jump_margin`` [rad] absorbs sensor noise).

A flagged joint's adaptation is frozen and its gains (K_s, K_d and the feedforward) ramp
to ``gain_floor`` × their value over ``ramp_time``; they ramp back once the joint is
cleared: a frozen joint when its reading changes again, a jump ``hold_time`` after the
last one. :meth:`SensorWatchdog.counters` reports ``sensor_frozen`` and ``sensor_jumps``
(events) and ``sensor_flagged_steps`` (joint-steps flagged); every controller merges them
into its :meth:`~compliant_hand.controllers.controller.Controller.counters`.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from compliant_hand.controllers import layout as L
from compliant_hand.controllers.safety import per_joint
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.hand_model.jit import load_kernels

_VLIM, _THR, _JUMP, _PREV, _STILL, _HOLD, _SCALE = (
    L.W_VLIM,
    L.W_THR,
    L.W_JUMP,
    L.W_PREV,
    L.W_STILL,
    L.W_HOLD,
    L.W_SCALE,
)
_HAVE_PREV, _TIMING, _ACTIVE = L.WS_HAVE_PREV, L.WS_TIMING, L.WS_ACTIVE
_FROZEN, _JUMPS, _FLAGGED = L.WS_FROZEN, L.WS_JUMPS, L.WS_FLAGGED


class SensorWatchdog:
    """Per-joint plausibility checks of the measured position (see the module docstring).

    Args:
        nv: number of joints.
        effort_limit: effort limits (nv,) [N m]; ``frozen_torque`` is a fraction of them
            (a joint with an infinite limit is never flagged frozen).
        velocity_limit: velocity limits (nv,) [rad/s] (inf: no jump check).
        frozen_time: how long a frozen reading under torque is tolerated [s].
        frozen_torque: the torque, as a fraction of the effort limit, that counts as large.
        noise_floor: changes up to this count as frozen [rad] (0: bit-identical).
        jump_margin: allowance above ``velocity_limit·dt`` for one step [rad].
        hold_time: how long a jump keeps its joint flagged [s].
        ramp_time: time for the gain scale to go from 1 to ``gain_floor`` (and back) [s].
        gain_floor: the scale a flagged joint's gains end at (0..1).
    """

    COUNTERS = ("sensor_frozen", "sensor_jumps", "sensor_flagged_steps")

    def __init__(
        self,
        nv: int,
        *,
        effort_limit: npt.ArrayLike,
        velocity_limit: npt.ArrayLike,
        frozen_time: float = 0.05,
        frozen_torque: float = 0.5,
        noise_floor: float = 0.0,
        jump_margin: float = 0.05,
        hold_time: float = 0.2,
        ramp_time: float = 0.1,
        gain_floor: float = 0.2,
    ):
        self.nv = int(nv)
        self.effort_limit = per_joint(effort_limit, self.nv, "effort_limit", allow_inf=True)
        self.velocity_limit = per_joint(velocity_limit, self.nv, "velocity_limit", allow_inf=True)
        for name, value in (
            ("frozen_time", frozen_time),
            ("hold_time", hold_time),
            ("ramp_time", ramp_time),
        ):
            if not (math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"watchdog {name} must be > 0 [s], got {value!r}")
        for name, value in (("noise_floor", noise_floor), ("jump_margin", jump_margin)):
            if not (math.isfinite(value) and value >= 0):
                raise InvalidParameterError(f"watchdog {name} must be >= 0 [rad], got {value!r}")
        if not (0.0 < frozen_torque and math.isfinite(frozen_torque)):
            raise InvalidParameterError(f"watchdog frozen_torque must be > 0, got {frozen_torque!r}")
        if not 0.0 <= gain_floor <= 1.0:
            raise InvalidParameterError(f"watchdog gain_floor must be in [0, 1], got {gain_floor!r}")
        self.frozen_time, self.frozen_torque = float(frozen_time), float(frozen_torque)
        self.noise_floor, self.jump_margin = float(noise_floor), float(jump_margin)
        self.hold_time, self.ramp_time, self.gain_floor = (
            float(hold_time),
            float(ramp_time),
            float(gain_floor),
        )
        nv = self.nv
        self._buf = np.zeros((L.WATCHDOG_ROWS, nv))  # rows: layout.W_* (velocity limit ... scale)
        self._buf[_VLIM] = self.velocity_limit
        self._buf[_THR] = self.frozen_torque * self.effort_limit
        self._flags = np.zeros((2, nv), dtype=bool)  # rows: frozen, flagged
        self._fs = np.array(
            [math.nan, self.noise_floor, self.jump_margin, self.frozen_time, self.hold_time]
            + [self.ramp_time, self.gain_floor]
        )
        self._st = np.zeros(6, dtype=np.int64)  # have_prev, timing, active, then the counters
        self._step = np.empty(nv)
        self._moved = np.empty(nv, dtype=bool)
        self._pushed = np.empty(nv, dtype=bool)
        self.frozen, self.flagged = self._flags[0], self._flags[1]
        self.scale = self._buf[_SCALE]
        self._kernels = load_kernels("compliant_hand.controllers.kernels")
        self.reset()

    def reset(self) -> None:
        """Forget the history; every joint is trusted and at full gain."""
        self._st[:] = 0
        self._buf[_STILL:_SCALE] = 0.0  # still (time frozen under large torque [s]), hold [s]
        self._buf[_SCALE] = 1.0
        self._flags[:] = False

    def _rehome(self, buf: np.ndarray, fs: np.ndarray, st: np.ndarray) -> None:
        """Move the state into the given views (a controller's packed buffers); values kept."""
        buf[:], fs[:], st[:] = self._buf, self._fs, self._st
        self._buf, self._fs, self._st = buf, fs, st
        self.scale = buf[_SCALE]

    @property
    def active(self) -> bool:
        """Whether any joint is flagged or not yet back at full gain."""
        return bool(self._st[_ACTIVE])

    def counters(self) -> dict[str, int]:
        """``sensor_frozen``, ``sensor_jumps`` (events) and ``sensor_flagged_steps`` since the reset."""
        return dict(zip(self.COUNTERS, self._st[L.WS_COUNT :].tolist(), strict=True))

    def check(self, q: np.ndarray, dt: float, tau: np.ndarray | None) -> None:
        """Update the flags and the gain scale with this step's reading ``q`` [rad].

        Args:
            q: the measured positions (nv,) [rad] (finite).
            dt: time since the previous reading [s].
            tau: the torque commanded on the previous step (nv,) [N m], ``None`` at the start.
        """
        if self._kernels is not None:
            have = tau is not None
            self._kernels.watchdog_check(
                q, dt, tau if have else q, have, self._buf, self._flags, self._fs, self._st
            )
            return
        self._check_numpy(q, dt, tau)

    def _check_numpy(self, q: np.ndarray, dt: float, tau: np.ndarray | None) -> None:
        """The reference step (the compiled kernel computes the same, in place)."""
        st, buf = self._st, self._buf
        prev = buf[_PREV]
        if not st[_HAVE_PREV]:
            prev[:] = q
            st[_HAVE_PREV] = 1
            return
        step, moved, pushed = self._step, self._moved, self._pushed
        np.subtract(q, prev, out=step)
        np.abs(step, out=step)
        prev[:] = q
        jump, still, hold = buf[_JUMP], buf[_STILL], buf[_HOLD]
        if dt != self._fs[0]:  # cache the jump threshold for a constant control period
            np.add(self.velocity_limit * dt, self.jump_margin, out=jump)
            self._fs[0] = dt
        np.greater(step, jump, out=moved)
        if moved.any():
            st[_JUMPS] += int(np.count_nonzero(moved))
            hold[moved] = self.hold_time
            st[_ACTIVE] = 1
        np.greater(step, self.noise_floor, out=moved)  # now: the reading changed
        if tau is not None:
            np.abs(tau, out=step)
            np.greater_equal(step, buf[_THR], out=pushed)
            np.greater(pushed, moved, out=pushed)  # pushed hard and not moving
            if st[_TIMING] or pushed.any():
                still[:] = np.where(pushed, still + dt, 0.0)
                st[_TIMING] = bool(pushed.any())
                newly = (still >= self.frozen_time) & ~self.frozen
                if newly.any():
                    st[_FROZEN] += int(np.count_nonzero(newly))
                    self.frozen |= newly
                    st[_ACTIVE] = 1
        if not st[_ACTIVE]:
            return
        self.frozen &= ~moved  # cleared as soon as the reading changes again
        np.subtract(hold, dt, out=hold)
        np.maximum(hold, 0.0, out=hold)
        flagged = self.flagged
        np.greater(hold, 0, out=flagged)
        flagged |= self.frozen
        n = int(np.count_nonzero(flagged))
        st[_FLAGGED] += n
        rate = (1.0 - self.gain_floor) * dt / self.ramp_time
        self.scale[:] = np.where(
            flagged, np.maximum(self.scale - rate, self.gain_floor), np.minimum(self.scale + rate, 1.0)
        )
        st[_ACTIVE] = bool(n) or bool((self.scale < 1.0).any())

    def params(self) -> dict:
        """JSON-serialisable parameters."""
        return {
            "frozen_time": self.frozen_time,
            "frozen_torque": self.frozen_torque,
            "noise_floor": self.noise_floor,
            "jump_margin": self.jump_margin,
            "hold_time": self.hold_time,
            "ramp_time": self.ramp_time,
            "gain_floor": self.gain_floor,
        }
