"""The compiled control step of :class:`~compliant_hand.controllers.controller.Controller`.

:class:`CompiledStep` (a mixin of every controller) packs the target filter's, the sensor
watchdog's and the controller's state into one arena (:mod:`~compliant_hand.controllers.layout`),
and calls the kernels of :mod:`~compliant_hand.controllers.kernels`: the whole step in one
call for the built-in model terms (``"gravity"``, ``"none"``), else the law after a Python
model term. The numpy code of the controllers stays the reference; the kernels compute the
same numbers.

The whole step is the hot path (a few µs of Python around Pinocchio and the kernel), so it
calls the kernel's compiled entry point directly (:func:`~compliant_hand.hand_model.jit.compiled_entry`,
bound once to the argument types, see :meth:`CompiledStep._bind_step`), passes the state as
one array, lets the kernel serve the phase basis from the arena, and (adaptive step) reads
the kernel's status only when the returned J_e is NaN. Every step's outputs are new arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from compliant_hand.controllers import layout as L
from compliant_hand.controllers.model_terms import ReferenceDynamics
from compliant_hand.controllers.outputs import ControlOutput
from compliant_hand.hand_model.jit import compiled_entry

if TYPE_CHECKING:
    from compliant_hand.hand_model import HandModel

_new_output = tuple.__new__  # a ControlOutput without NamedTuple.__new__'s extra call (hot path)
_empty, _BOOL = np.empty, np.dtype(np.bool_)
_ANY = (0, 3, 4, 6)  # the compiled step's arguments from outside: raw, q, v, the model term's source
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
    model_term: Any
    _none: np.ndarray
    _constant_gains: Any
    _step_kernel: Any
    _zeros: np.ndarray
    basis: Any
    _nonfinite: Callable[[np.ndarray], None]

    def _pack(self, n_basis: int = 0) -> None:
        """Put the filter's, the watchdog's and the controller's state into one arena (layout).

        Called again with the number of basis functions by the adaptive controller (its
        weights and basis block live there too); the values packed so far are kept.
        """
        nv = self.nv
        s, i, th, g, size = L.arena_offsets(nv, n_basis)
        A = np.zeros(size)
        R, S, I = A[:s].reshape(L.R_SIZE, nv), A[s:i], A[i:th].view(np.int64)  # noqa: E741
        if hasattr(self, "_A"):
            R[:], S[:], I[:] = self._R, self._S, self._I
        self._A, self._R, self._S, self._I = A, R, S, I
        self._TH = A[th:g].reshape(3, 3, nv, n_basis)  # θ − base, then its bounds (adaptive)
        self._G = A[g:].reshape(L.BASIS_BLOCK, n_basis)  # the basis block (adaptive)
        I[L.I_STEP[0] + L.STEP_NB] = n_basis
        self.target_filter._rehome(R[slice(*L.R_FILTER)], S[slice(*L.S_FILTER)], I[slice(*L.I_FILTER)])
        wd = self.watchdog
        if wd is not None:
            wd._rehome(R[slice(*L.R_WATCHDOG)], S[slice(*L.S_WATCHDOG)], I[slice(*L.I_WATCHDOG)])
            self._B = wd._flags
            I[L.I_STEP[0] + L.STEP_HAS_WD] = 1
        else:
            R[L.R_WATCHDOG[0] + L.W_SCALE] = 1.0
            self._B = np.zeros((2, nv), dtype=bool)
        self._cbuf, self._cst = R[slice(*L.R_CONTROL)], I[slice(*L.I_CONTROL)]
        self._cbuf[L.CB_EFFORT], self._cbuf[L.CB_NEG] = self.effort_limit, -self.effort_limit
        self._neg_limit, self._last_tau = self._cbuf[L.CB_NEG], self._cbuf[L.CB_LAST]
        R[L.R_PI] = self.pi
        self.pi = R[L.R_PI]
        self._wd_idle = (R[L.R_WATCHDOG[0] + L.W_SCALE], self._B[1])  # scale 1, nothing flagged
        self._entry, self._entry_M = None, None  # the compiled step's entry point, bound to M

    def _watchdog_inputs(self) -> tuple[np.ndarray, np.ndarray, bool]:
        """(scale, flagged, active) of the sensor watchdog for a compiled law (idle without one)."""
        wd = self.watchdog
        if wd is None:
            return self._wd_idle[0], self._wd_idle[1], False
        return wd.scale, wd.flagged, bool(wd._st[L.WS_ACTIVE])

    def _term_source(self) -> np.ndarray:
        """What a fused step copies as τ_model: g(q) (a view; compute has checked the model) or 0."""
        return self.hand._gv if self._gravity_term else self._none

    def _constant_fast(self, tau_m, e, e_dot, eps, dt, M, out, sat):
        """The compiled law of constant-gain controllers (``self._constant_gains``)."""
        scale, _, active = self._watchdog_inputs()
        if not self._kernels.constant_law(
            tau_m, self._gain_rows, e, e_dot, scale, active, self._cbuf, self._cst, out, sat
        ):
            return None
        return (out[L.O_K], out[L.O_D], out[L.O_FF]) if active else self._constant_gains

    def _constant_fused(self, raw, dt, code, q, v, M):
        """The whole step of a constant-gain controller with a built-in model term, compiled."""
        out, sat = _empty(self._out_shape), _empty(self.nv, _BOOL)
        step = self._entry if M is self._entry_M else self._bind_step
        cost = step(raw, dt, code, q, v, M, self._term_source(), self._A, self._B, out, sat)
        status = self._cst[_STATUS]
        if status == L.STATUS_OK:
            gains = self._constant_gains
        elif status == L.STATUS_SCALED:
            gains = out[_K], out[_D], out[_FF]
        else:
            self._nonfinite(self.hand.q)
        tau_m = out[_TAU_M] if self._gravity_term else self._none
        return _new_output(ControlOutput, (out[_TAU], *gains, cost, tau_m, out[_TARGET], sat, out[_RAW]))

    def _bind_step(self, raw, dt, code, q, v, M, *rest):
        """Bind ``self._entry`` to the compiled step for these arrays (M's layout), then call it.

        The entry point skips numba's type dispatch, so it is built for fixed types: float64
        ``dt``, int64 ``code`` and float64 (nv,) vectors of any strides (``raw``, ``q``, ``v``,
        the model term's source: :meth:`Controller.compute` checks ``raw``, the hand model
        validates ``q`` and ``v``); the other arrays are the controller's own. ``M`` is
        Pinocchio's buffer: a new object (the hand's data replaced) binds again.
        """
        z = self._zeros  # an example of each vector's type: float64 (nv,), read-only
        self._entry = compiled_entry(self._step_kernel, z, 0.0, 0, z, z, M, z, *rest[1:], any_layout=_ANY)
        self._entry_M = M
        return self._entry(raw, dt, code, q, v, M, *rest)

    def _reference_fused(self, raw, dt, code, q, v, M):
        """The whole step with ``tau_model="reference_dynamics"`` (no v_des, no a_des), compiled.

        The front kernel (filter ... watchdog) also forms the RNEA inputs the model term would
        (:func:`~compliant_hand.controllers.kernels.reference_front`), Pinocchio runs the two
        passes (:meth:`HandModel.inertial_torque`), the back kernel the phase, law and torque.
        """
        out, sat, ref = _empty(self._out_shape), _empty(self.nv, _BOOL), self._ref_rows
        if M is not self._ref_M:
            self._bind_reference(M)
        front, back = self._ref_entries
        A, B = self._A, self._B
        cost = front(raw, dt, code, q, v, M, A, B, out, ref)
        hand = self.hand
        r1, r2 = hand._rnea_pair(ref[0], ref[1], ref[2])  # M q̈_r + C q̇_r = r1 − r2 (+ g in back)
        while not back(dt, v, M, r1, r2, hand._gv, A, B, out, sat):  # g: compute checked the model
            if self._cst[_STATUS] != L.STATUS_FILL:
                self._nonfinite(hand.q)
            self.basis._fill(dt)  # the basis block ran out: the next one, again
        if self._ref_constant and self._cst[_STATUS] != L.STATUS_SCALED:
            gains = self._constant_gains
        else:
            gains = out[_K], out[_D], out[_FF]
        tau_m = out[_TAU_M]
        return _new_output(ControlOutput, (out[_TAU], *gains, cost, tau_m, out[_TARGET], sat, out[_RAW]))

    def _bind_reference(self, M) -> None:
        """The entry points of the reference step's two kernels for these arrays (see :meth:`_bind_step`)."""
        kern, z = self._kernels, self._zeros
        back = kern.constant_back if self._ref_constant else kern.adaptive_back
        out, sat = _empty(self._out_shape), _empty(self.nv, _BOOL)
        A, B, rows = self._A, self._B, self._ref_rows
        front = compiled_entry(kern.reference_front, z, 0.0, 0, z, z, M, A, B, out, rows, any_layout=_ANY[:3])
        back = compiled_entry(back, 0.0, z, M, z, z, z, A, B, out, sat, any_layout=(1, 3, 4, 5))
        self._ref_entries = front, back
        self._ref_M = M

    def _enable_reference(self, constant: bool) -> None:
        """Use the compiled reference-dynamics step (a ReferenceDynamics term, kernels running)."""
        self._fused, self._ref_rows, self._ref_M = self._reference_fused, np.empty((3, self.nv)), None
        self._ref_constant = constant  # constant gains (their back kernel, shared gain arrays)

    def _enable_constant_fast(self, owner: Any) -> None:
        """Use the compiled constant law when kernels run and ``owner``'s hooks are not overridden."""
        cls: Any = type(self)
        if self._kernels is not None and cls.gains is owner.gains and cls.advance is owner.advance:
            self._gain_rows = self._R[slice(*L.R_GAINS)]
            self._gain_rows[:] = np.stack(self._constant_gains)
            self._fast = self._constant_fast
            if self._builtin_term:
                self._fused, self._step_kernel = self._constant_fused, self._kernels.constant_step
            elif type(self.model_term) is ReferenceDynamics:  # compiled around two RNEA passes
                self._enable_reference(constant=True)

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

    def _adaptive_fused(self, raw, dt, code, q, v, M):
        """The whole step with a built-in model term, compiled (phase, filter ... saturation)."""
        out, sat = _empty(self._out_shape), _empty(self.nv, _BOOL)
        step = self._entry if M is self._entry_M else self._bind_step
        grav = self._gravity_term
        cost = step(raw, dt, code, q, v, M, self.hand._gv if grav else self._none, self._A, self._B, out, sat)
        if cost != cost and self._cst[_STATUS]:  # NaN: a status to act on (or a NaN J_e, status 0)
            if self._cst[_STATUS] == L.STATUS_FILL:  # the basis block ran out: the next one, again
                self.basis._fill(dt)
                return self._adaptive_fused(raw, dt, code, q, v, M)
            self._nonfinite(self.hand.q)
        return _new_output(
            ControlOutput,
            (out[_TAU], out[_K], out[_D], out[_FF], cost, out[_TAU_M] if grav else self._none, out[_TARGET],
             sat, out[_RAW]),
        )  # fmt: skip

    def _enable_adaptive_fast(self, owner: Any) -> None:
        """Use the compiled adaptive law when kernels run and ``owner``'s hooks are not overridden."""
        cls: Any = type(self)
        if self._kernels is not None and cls.advance is owner.advance and cls.gains is owner.gains:
            self._fast = self._adaptive_fast
            if self._builtin_term:
                self._fused, self._step_kernel = self._adaptive_fused, self._kernels.adaptive_step
            elif type(self.model_term) is ReferenceDynamics:
                self._enable_reference(constant=False)
