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

from compliant_hand.controllers.safety import per_joint
from compliant_hand.exceptions import InvalidParameterError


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
        self._torque_threshold = self.frozen_torque * self.effort_limit
        self.reset()

    def reset(self) -> None:
        """Forget the history; every joint is trusted and at full gain."""
        self._q: np.ndarray | None = None
        self._dt: float | None = None
        self._step = np.empty(self.nv)
        self._moved = np.empty(self.nv, dtype=bool)
        self._pushed = np.empty(self.nv, dtype=bool)
        self._timing = False  # some joint's frozen timer runs
        self._still = np.zeros(self.nv)  # time the reading has been frozen under large torque [s]
        self._hold = np.zeros(self.nv)  # remaining jump hold [s]
        self.frozen = np.zeros(self.nv, dtype=bool)
        self.flagged = np.zeros(self.nv, dtype=bool)
        self.scale = np.ones(self.nv)
        self.active = False  # any joint flagged or not yet back at full gain
        self._counts = dict.fromkeys(self.COUNTERS, 0)

    def counters(self) -> dict[str, int]:
        """``sensor_frozen``, ``sensor_jumps`` (events) and ``sensor_flagged_steps`` since the reset."""
        return dict(self._counts)

    def check(self, q: np.ndarray, dt: float, tau: np.ndarray | None) -> None:
        """Update the flags and the gain scale with this step's reading ``q`` [rad].

        Args:
            q: the measured positions (nv,) [rad] (finite).
            dt: time since the previous reading [s].
            tau: the torque commanded on the previous step (nv,) [N m], ``None`` at the start.
        """
        prev = self._q
        if prev is None:
            self._q = q.copy()
            return
        step, moved, pushed = self._step, self._moved, self._pushed
        np.subtract(q, prev, out=step)
        np.abs(step, out=step)
        prev[:] = q
        if dt != self._dt:  # cache the jump threshold for a constant control period
            self._jump = self.velocity_limit * dt + self.jump_margin
            self._dt = dt
        np.greater(step, self._jump, out=moved)
        if moved.any():
            self._counts["sensor_jumps"] += int(np.count_nonzero(moved))
            self._hold[moved] = self.hold_time
            self.active = True
        np.greater(step, self.noise_floor, out=moved)  # now: the reading changed
        if tau is not None:
            np.abs(tau, out=step)
            np.greater_equal(step, self._torque_threshold, out=pushed)
            np.greater(pushed, moved, out=pushed)  # pushed hard and not moving
            if self._timing or pushed.any():
                self._still = np.where(pushed, self._still + dt, 0.0)
                self._timing = bool(pushed.any())
                newly = (self._still >= self.frozen_time) & ~self.frozen
                if newly.any():
                    self._counts["sensor_frozen"] += int(np.count_nonzero(newly))
                    self.frozen |= newly
                    self.active = True
        if not self.active:
            return
        self.frozen &= ~moved  # cleared as soon as the reading changes again
        np.subtract(self._hold, dt, out=self._hold)
        np.maximum(self._hold, 0.0, out=self._hold)
        flagged = self.frozen | (self._hold > 0)
        self.flagged = flagged
        n = int(np.count_nonzero(flagged))
        self._counts["sensor_flagged_steps"] += n
        rate = (1.0 - self.gain_floor) * dt / self.ramp_time
        self.scale = np.where(
            flagged, np.maximum(self.scale - rate, self.gain_floor), np.minimum(self.scale + rate, 1.0)
        )
        self.active = bool(n) or bool((self.scale < 1.0).any())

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
