"""The compiled control step of :class:`~compliant_hand.controllers.controller.Controller`.

:class:`CompiledStep` (a mixin of every controller) packs the target filter's, the sensor
watchdog's and the controller's state into the three arrays of
:mod:`~compliant_hand.controllers.layout`, and calls the kernels of
:mod:`~compliant_hand.controllers.kernels`: the whole step in one call for the built-in
model terms (``"gravity"``, ``"none"``), else the law after a Python model term. The
numpy code of the controllers stays the reference; the kernels compute the same numbers.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from compliant_hand.controllers import layout as L
from compliant_hand.controllers.outputs import ControlOutput

if TYPE_CHECKING:
    from compliant_hand.hand_model import HandModel

_new_output = tuple.__new__  # a ControlOutput without NamedTuple.__new__'s extra call (hot path)
_TARGET, _TAU_M, _TAU, _RAW, _K, _D, _FF = L.O_TARGET, L.O_TAU_M, L.O_TAU, L.O_RAW, L.O_K, L.O_D, L.O_FF
_STATUS = L.CS_STATUS


class CompiledStep:
    """Packing and the compiled calls (used by :meth:`Controller.compute` when kernels run)."""

    # set by Controller (and its subclasses); declared for the type checker
    nv: int
    hand: HandModel
    pi: np.ndarray
    effort_limit: np.ndarray
    target_filter: Any
    watchdog: Any
    _kernels: Any
    _fast: Any
    _fused: Any
    _gravity_term: bool
    _builtin_term: bool
    _none: np.ndarray
    _constant_gains: Any
    _step_kernel: Any
    _has_wd: bool
    basis: Any
    _TH: np.ndarray
    _nonfinite: Callable[[np.ndarray], None]

    def _pack(self) -> None:
        """Put the filter's, the watchdog's and the controller's state into three arrays (layout)."""
        nv = self.nv
        R, S, I = np.zeros((L.R_SIZE, nv)), np.zeros(L.S_SIZE), np.zeros(L.I_SIZE, dtype=np.int64)  # noqa: E741
        self._R, self._S, self._I = R, S, I
        self.target_filter._rehome(R[slice(*L.R_FILTER)], S[slice(*L.S_FILTER)], I[slice(*L.I_FILTER)])
        wd = self.watchdog
        if wd is not None:
            wd._rehome(R[slice(*L.R_WATCHDOG)], S[slice(*L.S_WATCHDOG)], I[slice(*L.I_WATCHDOG)])
            self._B = wd._flags
        else:
            R[L.R_WATCHDOG[0] + L.W_SCALE] = 1.0
            self._B = np.zeros((2, nv), dtype=bool)
        self._cbuf, self._cst = R[slice(*L.R_CONTROL)], I[slice(*L.I_CONTROL)]
        self._cbuf[L.CB_EFFORT], self._cbuf[L.CB_NEG] = self.effort_limit, -self.effort_limit
        self._neg_limit, self._last_tau = self._cbuf[L.CB_NEG], self._cbuf[L.CB_LAST]
        R[L.R_PI] = self.pi
        self.pi = R[L.R_PI]
        self._wd_idle = (R[L.R_WATCHDOG[0] + L.W_SCALE], self._B[1])  # scale 1, nothing flagged

    def _watchdog_inputs(self) -> tuple[np.ndarray, np.ndarray, bool]:
        """(scale, flagged, active) of the sensor watchdog for a compiled law (idle without one)."""
        wd = self.watchdog
        if wd is None:
            return self._wd_idle[0], self._wd_idle[1], False
        return wd.scale, wd.flagged, bool(wd._st[L.WS_ACTIVE])

    def _term_source(self) -> np.ndarray:
        """What a fused step copies as τ_model: g(q) (a view; compute has checked the model) or 0."""
        return self.hand._gv if self._gravity_term else self._none

    def _output(self, out: np.ndarray, sat: np.ndarray, cost: float, gains=None) -> ControlOutput:
        """The ControlOutput of a fused step (``gains``: shared constant ones, else out's rows)."""
        if self._cst[_STATUS]:
            self._nonfinite(self.hand.q)
        if gains is None:
            gains = out[_K], out[_D], out[_FF]
        tau_m = out[_TAU_M] if self._gravity_term else self._none
        return _new_output(ControlOutput, (out[_TAU], *gains, cost, tau_m, out[_TARGET], sat, out[_RAW]))

    def _constant_fast(self, tau_m, e, e_dot, eps, dt, M, out, sat):
        """The compiled law of constant-gain controllers (``self._constant_gains``)."""
        scale, _, active = self._watchdog_inputs()
        if not self._kernels.constant_law(
            tau_m, self._gain_rows, e, e_dot, scale, active, self._cbuf, self._cst, out, sat
        ):
            return None
        return (out[L.O_K], out[L.O_D], out[L.O_FF]) if active else self._constant_gains

    def _constant_fused(self, raw, dt, code, q, e_dot, M):
        """The whole step of a constant-gain controller with a built-in model term, compiled."""
        out, sat = np.empty(self._out_shape), np.empty(self.nv, dtype=bool)
        wd = self.watchdog
        cost = self._kernels.constant_step(
            raw, dt, code, q, e_dot, M, self._term_source(), self._R, self._S, self._I, self._B, out, sat,
            wd is not None,
        )  # fmt: skip
        active = wd is not None and self._I[L.I_WATCHDOG[0] + L.WS_ACTIVE]
        return self._output(out, sat, cost, None if active else self._constant_gains)

    def _enable_constant_fast(self, owner: Any) -> None:
        """Use the compiled constant law when kernels run and ``owner``'s hooks are not overridden."""
        cls: Any = type(self)
        if self._kernels is not None and cls.gains is owner.gains and cls.advance is owner.advance:
            self._gain_rows = self._R[slice(*L.R_GAINS)]
            self._gain_rows[:] = np.stack(self._constant_gains)
            self._fast = self._constant_fast
            if self._builtin_term:
                self._fused = self._constant_fused

    def _adaptive_fast(self, tau_m, e, e_dot, eps, dt, M, out, sat):
        """:meth:`advance`, :meth:`gains`, the watchdog scale and the torque, compiled (same numbers)."""
        g = self.basis.step(dt)
        scale, flagged, active = self._watchdog_inputs()
        stale = self.target_filter._st[L.ST_STALE] != 0
        ok = self._kernels.adaptive_law(
            tau_m, e, e_dot, eps, dt, M, g, self._TH, self._pj, self._afs, self._aflags, stale, scale,
            flagged, active, self._cbuf, self._cst, out, sat,
        )  # fmt: skip
        return (out[L.O_K], out[L.O_D], out[L.O_FF]) if ok else None

    def _adaptive_fused(self, raw, dt, code, q, e_dot, M):
        """The whole step with a built-in model term, compiled (filter ... saturation)."""
        g = self.basis.step(dt)
        out, sat = np.empty(self._out_shape), np.empty(self.nv, dtype=bool)
        grav = self._gravity_term
        cost = self._step_kernel(
            raw, dt, code, q, e_dot, M, self.hand._gv if grav else self._none, g, self._R, self._S, self._I,
            self._B, self._TH, out, sat, self._has_wd,
        )  # fmt: skip
        if self._cst[_STATUS]:
            self._nonfinite(self.hand.q)
        tau_m = out[_TAU_M] if grav else self._none
        return _new_output(
            ControlOutput, (out[_TAU], out[_K], out[_D], out[_FF], cost, tau_m, out[_TARGET], sat, out[_RAW])
        )

    def _enable_adaptive_fast(self, owner: Any) -> None:
        """Use the compiled adaptive law when kernels run and ``owner``'s hooks are not overridden."""
        cls: Any = type(self)
        if self._kernels is not None and cls.advance is owner.advance and cls.gains is owner.gains:
            self._fast = self._adaptive_fast
            if self._builtin_term:
                self._fused = self._adaptive_fused
                self._step_kernel, self._has_wd = self._kernels.adaptive_step, self.watchdog is not None
