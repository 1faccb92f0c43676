"""numba kernels of the control step: the same numbers as the numpy reference, bit for bit.

Each kernel mirrors one numpy implementation (the reference, which stays the definition):
:meth:`TargetFilter._filter_numpy <compliant_hand.controllers.safety.TargetFilter>`,
:meth:`SensorWatchdog._check_numpy <compliant_hand.controllers.watchdog.SensorWatchdog>`,
the adaptation and gains of the adaptive controller and the torque law with saturation of
:class:`~compliant_hand.controllers.controller.Controller`. Every elementwise operation is
the same IEEE operation in the same order (no fast-math, no fused multiply-add), maxima and
minima propagate NaN as ``np.maximum``/``np.minimum`` do, and the reductions (``ε·ε``,
``εᵀMε``, ``θᵀg``) call ``np.dot``, which numba hands to the same BLAS routines numpy uses.
tests/test_speed_paths.py checks both paths against each other over random sequences.

State lives in the objects' preallocated buffers (row layouts: the ``*_ROWS`` constants of
the owning modules); the kernels update them in place. The whole-step kernels
(:func:`adaptive_step`, :func:`constant_step`) take a controller's whole state as one array,
the arena of :func:`~compliant_hand.controllers.layout.arena_offsets`, use its scratch rows
instead of allocating, and return J_e, or NaN with a status in ``CS_STATUS`` (layout
``STATUS_*``). :func:`reference_front` and :func:`adaptive_back`/:func:`constant_back` are
the two halves of a step around the RNEA passes of ``tau_model="reference_dynamics"``.
The layout constants are compiled in: numba's cache follows this file only, so a change of
layout.py alone needs the cache cleared. Imported only when
:func:`~compliant_hand.hand_model.jit.kernels_enabled`.

The module is one idea, the compiled control step, and stays one file for that cache: a
kernel cached from another file would not see a change of the helpers it inlines from here.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from compliant_hand.controllers import layout as L


@njit(inline="always")
def _max(a, b):  # np.maximum: NaN if either is NaN
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


@njit(inline="always")
def _min(a, b):  # np.minimum
    if a != a:
        return a
    if b != b:
        return b
    return a if a <= b else b


@njit(inline="always")
def _clamp(x, lo, hi):  # np.minimum(np.maximum(x, lo), hi) for bounds that are never NaN
    x = lo if x < lo else x
    return hi if x > hi else x


@njit(cache=True, nogil=True)
def filter_into(raw, dt, fresh, buf, fs, st, out):
    """TargetFilter step (``fresh``: -1 = decide by comparison, 0 = not fresh, 1 = fresh)."""
    nv = raw.shape[0]
    lo, hi, valid, target, last = buf[L.F_LO], buf[L.F_HI], buf[L.F_VALID], buf[L.F_TARGET], buf[L.F_RAW]
    st[L.C_STEPS] += 1
    nfin = 0
    for i in range(nv):
        if math.isfinite(raw[i]):
            nfin += 1
    all_finite = nfin == nv
    if st[L.ST_HAVE_VALID] == 0:
        for i in range(nv):
            mid = 0.5 * (lo[i] + hi[i])
            valid[i] = _min(_max(mid if math.isfinite(mid) else 0.0, lo[i]), hi[i])
        st[L.ST_HAVE_VALID] = 1
        st[L.ST_HAVE_TARGET] = 0
    if not all_finite:
        st[L.C_NONFINITE] += nv - nfin
    nclip = 0
    for i in range(nv):
        x = raw[i] if math.isfinite(raw[i]) else valid[i]
        c = _min(_max(x, lo[i]), hi[i])
        if c != x:
            nclip += 1
        valid[i] = c
    st[L.C_CLIPPED] += nclip
    if fresh < 0:
        is_fresh = all_finite
        if all_finite and st[L.ST_HAVE_RAW] == 1:
            is_fresh = False
            for i in range(nv):
                if raw[i] != last[i]:
                    is_fresh = True
                    break
    else:
        is_fresh = fresh == 1
    if all_finite:
        last[:] = raw
        st[L.ST_HAVE_RAW] = 1
    if is_fresh:
        fs[L.FS_SINCE] = 0.0
        st[L.ST_STALE] = 0
    else:
        fs[L.FS_SINCE] += dt
        if st[L.ST_HAS_STALE] == 1 and fs[L.FS_SINCE] >= fs[L.FS_STALE_AFTER]:
            if st[L.ST_STALE] == 0:
                st[L.C_STALE_EVENTS] += 1
            st[L.ST_STALE] = 1
    if st[L.ST_STALE] == 1:
        st[L.C_STALE_STEPS] += 1
    if st[L.ST_HAVE_TARGET] == 0 or st[L.ST_RATE_LIMITED] == 0:
        out[:] = valid
    else:
        step = buf[L.F_STEP]
        if dt != fs[L.FS_STEP_DT]:
            vmax = buf[L.F_VMAX]
            for i in range(nv):  # an unlimited joint's step stays inf (also at dt = 0, inf·0 = NaN)
                step[i] = vmax[i] * dt if vmax[i] < math.inf else math.inf
            fs[L.FS_STEP_DT] = dt
        nrate = 0
        for i in range(nv):
            o = _min(_max(valid[i], target[i] - step[i]), target[i] + step[i])
            if o != valid[i]:
                nrate += 1
            out[i] = o
        st[L.C_RATE] += nrate
    target[:] = out
    st[L.ST_HAVE_TARGET] = 1


@njit(inline="always")
def _errors(raw, dt, fresh, buf, fs, st, q, e_dot, pi, M, out, eps_m):
    """:func:`control_errors` with ``eps_m`` (nv,) as scratch for ``εᵀM``."""
    filter_into(raw, dt, fresh, buf, fs, st, out[L.O_TARGET])
    target, e, eps = out[L.O_TARGET], out[L.O_E], out[L.O_EPS]
    for i in range(q.shape[0]):
        e[i] = q[i] - target[i]
        eps[i] = e_dot[i] + pi[i] * e[i]
    np.dot(eps, M, eps_m)  # the gemv np.dot(eps, M) calls
    return 0.5 * np.dot(eps_m, eps)


@njit(cache=True, nogil=True)
def control_errors(raw, dt, fresh, buf, fs, st, q, e_dot, pi, M, out):
    """Filter into out[O_TARGET], then ``e = q − q_target`` (out[O_E]) and ``ε = ė + π e``; J_e."""
    return _errors(raw, dt, fresh, buf, fs, st, q, e_dot, pi, M, out, np.empty(q.shape[0]))


@njit(cache=True, nogil=True)
def watchdog_check(q, dt, tau, have_tau, buf, flags, fs, st):
    """SensorWatchdog.check (``flags`` rows: frozen, flagged)."""
    nv = q.shape[0]
    _watchdog(q, dt, tau, have_tau, buf, flags, fs, st, np.empty(nv, np.bool_), np.empty(nv, np.bool_))


@njit(inline="always")
def _watchdog(q, dt, tau, have_tau, buf, flags, fs, st, moved, pushed):
    """:func:`watchdog_check` with the scratch vectors ``moved`` and ``pushed`` (nv,) given."""
    nv = q.shape[0]
    prev = buf[L.W_PREV]
    if st[L.WS_HAVE_PREV] == 0:
        prev[:] = q
        st[L.WS_HAVE_PREV] = 1
        return
    frozen, flagged = flags[0], flags[1]
    still, hold, scale = buf[L.W_STILL], buf[L.W_HOLD], buf[L.W_SCALE]
    if dt != fs[L.WF_DT]:
        vlim, jump = buf[L.W_VLIM], buf[L.W_JUMP]
        for i in range(nv):
            jump[i] = vlim[i] * dt + fs[L.WF_MARGIN]
        fs[L.WF_DT] = dt
    jump = buf[L.W_JUMP]
    njump = 0
    for i in range(nv):
        step = abs(q[i] - prev[i])
        prev[i] = q[i]
        if step > jump[i]:
            njump += 1
            hold[i] = fs[L.WF_HOLD_TIME]
        moved[i] = step > fs[L.WF_NOISE]
    if njump:
        st[L.WS_JUMPS] += njump
        st[L.WS_ACTIVE] = 1
    if have_tau:
        thr = buf[L.W_THR]
        npushed = 0
        for i in range(nv):
            pushed[i] = abs(tau[i]) >= thr[i] and not moved[i]
            if pushed[i]:
                npushed += 1
        if st[L.WS_TIMING] == 1 or npushed:
            for i in range(nv):
                still[i] = still[i] + dt if pushed[i] else 0.0
            st[L.WS_TIMING] = 1 if npushed else 0
            nnew = 0
            for i in range(nv):
                if still[i] >= fs[L.WF_FROZEN_TIME] and not frozen[i]:
                    nnew += 1
                    frozen[i] = True
            if nnew:
                st[L.WS_FROZEN] += nnew
                st[L.WS_ACTIVE] = 1
    if st[L.WS_ACTIVE] == 0:
        return
    rate = (1.0 - fs[L.WF_FLOOR]) * dt / fs[L.WF_RAMP]
    nflag = 0
    below = False
    for i in range(nv):
        frozen[i] = frozen[i] and not moved[i]
        hold[i] = _max(hold[i] - dt, 0.0)
        flagged[i] = frozen[i] or hold[i] > 0
        if flagged[i]:
            nflag += 1
            scale[i] = _max(scale[i] - rate, fs[L.WF_FLOOR])
        else:
            scale[i] = _min(scale[i] + rate, 1.0)
        if scale[i] < 1.0:
            below = True
    st[L.WS_FLAGGED] += nflag
    st[L.WS_ACTIVE] = 1 if (nflag or below) else 0


@njit(inline="always")
def _torque(tau_m, K, D, ff, e, e_dot, cbuf, cst, out, sat):
    """τ = τ_model − v − K e − K_d ė into out[O_TAU], saturated; False (nothing counted) if non-finite."""
    nv = e.shape[0]
    tau, raw = out[L.O_TAU], out[L.O_RAW]
    for i in range(nv):
        r = tau_m[i] - ff[i]
        r = r - K[i] * e[i]
        raw[i] = r - D[i] * e_dot[i]
    for i in range(nv):
        if not math.isfinite(raw[i]):
            cst[L.CS_STATUS] = 1
            return False
    effort, neg, last = cbuf[L.CB_EFFORT], cbuf[L.CB_NEG], cbuf[L.CB_LAST]
    nsat = 0
    for i in range(nv):
        t = _max(_min(raw[i], effort[i]), neg[i])
        tau[i] = t
        last[i] = t
        sat[i] = t != raw[i]
        if sat[i]:
            nsat += 1
    cst[L.CS_HAVE_TAU] = 1
    cst[L.CS_STEPS] += 1
    cst[L.CS_STATUS] = 0
    if nsat:
        cst[L.CS_SAT] += nsat
        cst[L.CS_SAT_STEPS] += 1
    return True


@njit(cache=True, nogil=True)
def constant_law(tau_m, gains, e, e_dot, wd_scale, wd_active, cbuf, cst, out, sat):
    """Constant gains (rows K_s, K_d, v), scaled into out[O_K..O_FF] while the watchdog is active."""
    if wd_active:
        for r in range(3):
            row = out[L.O_K + r]
            for i in range(e.shape[0]):
                row[i] = gains[r, i] * wd_scale[i]
        return _torque(tau_m, out[L.O_K], out[L.O_D], out[L.O_FF], e, e_dot, cbuf, cst, out, sat)
    return _torque(tau_m, gains[0], gains[1], gains[2], e, e_dot, cbuf, cst, out, sat)


# fmt: off
@njit(cache=True, nogil=True)
def adaptive_law(tau_m, e, e_dot, eps, dt, M, g, TH, pj, afs, aflags, stale, wd_scale, wd_flagged,
                 wd_active, cbuf, cst, out, sat):
    """AdaptiveImpedanceController.advance + gains (+ watchdog scale), then the torque (TH: θ-δ, bounds)."""
    # fmt: on
    delta = TH[0]
    nv, nb = delta.shape[1], delta.shape[2]
    frozen = False
    if wd_active:
        for i in range(nv):
            if wd_flagged[i]:
                frozen = True
                break
    ramp = aflags[L.AG_HAS_RAMP] == 1
    if not (ramp and stale):
        inertia = aflags[L.AG_INERTIA] == 1
        rpm, rdt = pj[L.P_RATES_PER_M], pj[L.P_RATES_DT]
        if not inertia and afs[L.AF_CACHED_DT] != dt:
            rates = pj[L.P_RATES]
            for r in range(3):
                for i in range(nv):
                    rdt[r, i] = rates[r, i] * dt
            afs[L.AF_CACHED_DT] = dt
        forget = aflags[L.AG_FORGETTING] == 1
        factor = 1.0
        if forget:
            gamma = afs[L.AF_A] / (1.0 + afs[L.AF_B] * np.dot(eps, eps))
            factor = 1.0 - dt * gamma
        bounds = aflags[L.AG_BOUNDS] == 1
        dlo, dhi = TH[1], TH[2]
        for r in range(3):
            for i in range(nv):
                if frozen and wd_flagged[i]:
                    continue
                d = (e[i] if r == 0 else e_dot[i] if r == 1 else 1.0) * eps[i]  # rows of (e, ė, 1)·ε
                if inertia:
                    d *= rpm[r, i] * M[i, i]
                    d *= dt
                else:
                    d *= rdt[r, i]
                w, lo, hi = delta[r, i], dlo[r, i], dhi[r, i]
                if forget and bounds:  # the bounds are never NaN (layout: lo − base, hi − base)
                    for n in range(nb):
                        w[n] = _clamp(w[n] * factor + d * g[n], lo[n], hi[n])
                elif forget:
                    for n in range(nb):
                        w[n] = w[n] * factor + d * g[n]
                elif bounds:
                    for n in range(nb):
                        w[n] = _clamp(w[n] + d * g[n], lo[n], hi[n])
                else:
                    for n in range(nb):
                        w[n] = w[n] + d * g[n]
    if ramp:
        rate = (1.0 - afs[L.AF_FLOOR]) * dt / afs[L.AF_RAMP]
        if stale:
            afs[L.AF_SCALE] = max(afs[L.AF_SCALE] - rate, afs[L.AF_FLOOR])
        else:
            afs[L.AF_SCALE] = min(afs[L.AF_SCALE] + rate, 1.0)
    base, lo, hi = pj[L.P_BASE], pj[L.P_LO], pj[L.P_HI]
    scale = afs[L.AF_SCALE]
    bounded = aflags[L.AG_BOUNDS] == 1
    for r in range(3):
        row = out[L.O_K + r]
        np.dot(delta[r], g, row)  # one gemv per profile, as numpy's stacked matmul
        for i in range(nv):
            x = row[i] + base[r, i]
            if bounded:
                x = _clamp(x, lo[r, i], hi[r, i])
            if r < 2 and scale != 1.0:
                x *= scale
            if wd_active:
                x = x * wd_scale[i]
            row[i] = x
    return _torque(tau_m, out[L.O_K], out[L.O_D], out[L.O_FF], e, e_dot, cbuf, cst, out, sat)


@njit(inline="always")
def _arena(A, nv):
    """The arena's ``_R``, ``_S``, ``_I`` and where ``_TH`` starts (layout.arena_offsets)."""
    s = L.R_SIZE * nv
    i = s + L.S_SIZE
    th = i + L.I_SIZE
    return A[:s].reshape((L.R_SIZE, nv)), A[s:i], A[i:th].view(np.int64), th


@njit(inline="always")
def _front(raw, dt, fresh, q, e_dot, M, gsrc, R, S, I, B, out):  # noqa: E741
    """Filter, e, ε, J_e, the model term (copied from ``gsrc``) and the watchdog; (J_e, active)."""
    nv = q.shape[0]
    fbuf, ffs = R[L.R_FILTER[0] : L.R_FILTER[1]], S[L.S_FILTER[0] : L.S_FILTER[1]]
    fst, eps_m = I[L.I_FILTER[0] : L.I_FILTER[1]], R[L.R_SCRATCH[0]]
    cost = _errors(raw, dt, fresh, fbuf, ffs, fst, q, e_dot, R[L.R_PI], M, out, eps_m)
    out[L.O_TAU_M, :] = gsrc
    if I[L.I_STEP[0] + L.STEP_HAS_WD] == 0:
        return cost, False
    wbuf, wfs = R[L.R_WATCHDOG[0] : L.R_WATCHDOG[1]], S[L.S_WATCHDOG[0] : L.S_WATCHDOG[1]]
    wst = I[L.I_WATCHDOG[0] : L.I_WATCHDOG[1]]
    have_tau = I[L.I_CONTROL[0] + L.CS_HAVE_TAU] == 1
    flags = R[L.R_SCRATCH[0] + 1].view(np.bool_)
    tau = R[L.R_CONTROL[0] + L.CB_LAST]
    _watchdog(q, dt, tau, have_tau, wbuf, B, wfs, wst, flags[:nv], flags[nv : 2 * nv])
    return cost, wst[L.WS_ACTIVE] == 1


@njit(inline="always")
def _serve_basis(A, S, I, dt, nv, nb, th):  # noqa: E741
    """The phase step: g (N,) from the arena's basis block, or None (CS_STATUS = STATUS_FILL)."""
    pos, g0 = I[L.I_BASIS[0] : L.I_BASIS[1]], th + 9 * nv * nb  # the basis cursor, the block
    if pos[L.B_FROZEN] == 1:  # the current g: the block's last step served, or G[0] at cursor 0
        row = pos[L.B_NEXT] - 1 if pos[L.B_NEXT] > 0 else 0
        return A[g0 + row * nb : g0 + (row + 1) * nb], True
    k = pos[L.B_NEXT]
    if k == pos[L.B_SIZE] or dt != S[L.S_BASIS_DT]:
        I[L.I_CONTROL[0] + L.CS_STATUS] = L.STATUS_FILL
        return A[g0 : g0 + nb], False
    pos[L.B_NEXT] = k + 1
    return A[g0 + k * nb : g0 + (k + 1) * nb], True


@njit(inline="always")
def _adaptive_tail(dt, e_dot, M, g, A, R, S, I, B, th, active, out, sat):  # noqa: E741
    """The adaptive law and the torque after the front (τ_model in out[O_TAU_M]); False if non-finite."""
    nv = e_dot.shape[0]
    nb = I[L.I_STEP[0] + L.STEP_NB]
    TH = A[th : th + 9 * nv * nb].reshape((3, 3, nv, nb))
    pj = R[L.R_ADAPTIVE[0] : L.R_ADAPTIVE[1]].reshape((L.ADAPTIVE_BLOCKS, 3, nv))
    afs, aflags = S[L.S_ADAPTIVE[0] : L.S_ADAPTIVE[1]], I[L.I_ADAPTIVE[0] : L.I_ADAPTIVE[1]]
    stale = I[L.I_FILTER[0] + L.ST_STALE] == 1
    scale, cbuf = R[L.R_WATCHDOG[0] + L.W_SCALE], R[L.R_CONTROL[0] : L.R_CONTROL[1]]
    cst = I[L.I_CONTROL[0] : L.I_CONTROL[1]]
    return adaptive_law(out[L.O_TAU_M], out[L.O_E], e_dot, out[L.O_EPS], dt, M, g, TH, pj, afs, aflags, stale,
                        scale, B[1], active, cbuf, cst, out, sat)  # fmt: skip


@njit(cache=True, nogil=True)
def adaptive_step(raw, dt, fresh, q, e_dot, M, gsrc, A, B, out, sat):
    """One whole step of the adaptive controller with a built-in τ_model (``gsrc``: g(q) or 0).

    ``A``: the arena (layout). The phase steps first; at the end of a basis block (or a
    new dt) nothing is done and CS_STATUS says STATUS_FILL. Returns J_e, or NaN with a
    non-zero CS_STATUS (J_e itself may be NaN: CS_STATUS is 0 then).
    """
    nv = q.shape[0]
    R, S, I, th = _arena(A, nv)  # noqa: E741
    g, ok = _serve_basis(A, S, I, dt, nv, I[L.I_STEP[0] + L.STEP_NB], th)
    if not ok:
        return math.nan
    cost, active = _front(raw, dt, fresh, q, e_dot, M, gsrc, R, S, I, B, out)
    if _adaptive_tail(dt, e_dot, M, g, A, R, S, I, B, th, active, out, sat):
        return cost
    return math.nan


@njit(cache=True, nogil=True)
def constant_step(raw, dt, fresh, q, e_dot, M, gsrc, A, B, out, sat):
    """One whole step of a constant-gain controller (gains in R[R_GAINS]) with a built-in τ_model.

    Returns J_e (CS_STATUS: STATUS_SCALED while the watchdog scales the gains into out's
    rows), or NaN with CS_STATUS = STATUS_NONFINITE.
    """
    R, S, I, _ = _arena(A, q.shape[0])  # noqa: E741
    cost, active = _front(raw, dt, fresh, q, e_dot, M, gsrc, R, S, I, B, out)
    if _constant_tail(e_dot, R, I, active, out, sat):
        return cost
    return math.nan


@njit(inline="always")
def _constant_tail(e_dot, R, I, active, out, sat):  # noqa: E741
    """The constant-gain law and the torque after the front; False if non-finite."""
    gains, scale = R[L.R_GAINS[0] : L.R_GAINS[1]], R[L.R_WATCHDOG[0] + L.W_SCALE]
    cbuf, cst = R[L.R_CONTROL[0] : L.R_CONTROL[1]], I[L.I_CONTROL[0] : L.I_CONTROL[1]]
    if not constant_law(out[L.O_TAU_M], gains, out[L.O_E], e_dot, scale, active, cbuf, cst, out, sat):
        return False
    if active:
        cst[L.CS_STATUS] = L.STATUS_SCALED
    return True


@njit(cache=True, nogil=True)
def reference_front(raw, dt, fresh, q, v, M, A, B, out, ref):
    """The first half of a step with ``τ_model = "reference_dynamics"`` (no v_des, no a_des).

    Filter, e, ε, J_e and the watchdog (as :func:`adaptive_step`'s front), then the RNEA
    inputs of :meth:`HandModel.inertial_torque` for ``w = q̇_r = −π e`` and ``a = q̈_r = −π q̇``
    as :class:`~compliant_hand.controllers.model_terms.ReferenceDynamics` forms them:
    ``ref[0] = (v + w)/2``, ``ref[1] = ref[0] − w``, ``ref[2] = a``. Returns J_e.
    """
    nv = q.shape[0]
    R, S, I, _ = _arena(A, nv)  # noqa: E741
    cost, _ = _front(raw, dt, fresh, q, v, M, out[L.O_TAU_M], R, S, I, B, out)
    pi, e = R[L.R_PI], out[L.O_E]
    for i in range(nv):
        w = -pi[i] * e[i]
        vp = v[i] + w
        vp *= 0.5
        ref[0, i] = vp
        ref[1, i] = vp - w
        ref[2, i] = -pi[i] * v[i]
    return cost


@njit(inline="always")
def _reference_term(out, r1, r2, g):  # numpy's tau = r1; tau -= r2; tau += g, elementwise
    for i in range(out.shape[0]):
        out[i] = (r1[i] - r2[i]) + g[i]


@njit(cache=True, nogil=True)
def adaptive_back(dt, v, M, r1, r2, g_q, A, B, out, sat):
    """The second half: τ_model = ``(r1 − r2) + g_q`` into out[O_TAU_M], the phase, the law, the torque.

    ``r1``, ``r2``: the two RNEA passes of :meth:`HandModel.inertial_torque`, so τ_model is
    what :class:`~compliant_hand.controllers.model_terms.ReferenceDynamics` returns.

    True when done; False with CS_STATUS = STATUS_FILL (fill the basis block, call again)
    or STATUS_NONFINITE.
    """
    nv = v.shape[0]
    R, S, I, th = _arena(A, nv)  # noqa: E741
    g, ok = _serve_basis(A, S, I, dt, nv, I[L.I_STEP[0] + L.STEP_NB], th)
    if not ok:
        return False
    _reference_term(out[L.O_TAU_M], r1, r2, g_q)
    active = I[L.I_STEP[0] + L.STEP_HAS_WD] == 1 and I[L.I_WATCHDOG[0] + L.WS_ACTIVE] == 1
    return _adaptive_tail(dt, v, M, g, A, R, S, I, B, th, active, out, sat)


@njit(cache=True, nogil=True)
def constant_back(dt, v, M, r1, r2, g_q, A, B, out, sat):
    """The second half for constant gains: τ_model = ``(r1 − r2) + g_q``, the law, the torque."""
    R, S, I, _ = _arena(A, v.shape[0])  # noqa: E741
    _reference_term(out[L.O_TAU_M], r1, r2, g_q)
    active = I[L.I_STEP[0] + L.STEP_HAS_WD] == 1 and I[L.I_WATCHDOG[0] + L.WS_ACTIVE] == 1
    return _constant_tail(v, R, I, active, out, sat)


@njit(cache=True, nogil=True)
def basis_block(s, t, factor, dt, centres, neg_half_h, s_out, t_out, d_out):
    """Phases ``s_k = s_{k-1}·factor`` and times, and ``−½h(s_k − c)²`` per row (exp is numpy's)."""
    for k in range(s_out.shape[0]):
        s = s * factor
        t = t + dt
        s_out[k] = s
        t_out[k] = t
        for n in range(centres.shape[0]):
            d = s - centres[n]
            d = d * d
            d_out[k, n] = d * neg_half_h[n]


@njit(cache=True, nogil=True)
def basis_normalise(w, ones, g_prev, g_out):
    """``g_k = w_k / (w_k·1)``, or ``g_{k−1}`` where every Gaussian underflowed."""
    prev = g_prev
    for k in range(w.shape[0]):
        total = np.dot(w[k], ones)
        if total > 0.0:
            for n in range(w.shape[1]):
                g_out[k, n] = w[k, n] / total
        else:
            g_out[k, :] = prev
        prev = g_out[k]
