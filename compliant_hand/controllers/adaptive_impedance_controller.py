"""The seed's biomimetic adaptive impedance + feedforward controller (Section III-B)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from compliant_hand.controllers import layout as L
from compliant_hand.controllers.basis import PhaseBasis
from compliant_hand.controllers.controller import DEFAULT_CONTROL_DT, Controller, Gains, per_joint
from compliant_hand.controllers.fixed_impedance_controller import DEFAULT_IMPEDANCE_BANDWIDTH_HZ
from compliant_hand.controllers.gains import GainBounds, gain_bounds
from compliant_hand.controllers.model_terms import ModelTerm
from compliant_hand.exceptions import InvalidParameterError, UnknownNameError
from compliant_hand.hand_model import HandModel

_new_gains = tuple.__new__  # builds a Gains without NamedTuple.__new__'s extra call (hot path)
_BASE, _LO, _HI, _RATES, _RATES_DT, _RATES_PER_M = (
    L.P_BASE,
    L.P_LO,
    L.P_HI,
    L.P_RATES,
    L.P_RATES_DT,
    L.P_RATES_PER_M,
)

#: Adaptation rates per unit equivalent inertia (rate_x,i = c_x · m_eq,i with
#: m_eq,i = K_s0,i/ω₀², the inertia a pure-inertia joint would need for the default initial
#: stiffness at ω₀; m_eq = m_i when damping, friction and bounds do not bind):
#: c_k [s⁻² rad⁻³], c_d [s⁻¹ rad⁻³], c_v [s⁻² rad⁻¹].
DEFAULT_RATE_PER_INERTIA = {"k": 2.0e4, "d": 100.0, "v": 500.0}

#: Presets of the adaptive controller: parameter overrides on top of the constructor's
#: defaults. ``"default"`` is what we ship (= the constructor defaults); ``"seed_exact"``
#: is the paper (no forgetting, no bounds, no model term, fixed rates, τ_s = 1 s);
#: ``"seed_gravity"`` is the paper's laws on top of gravity compensation (an ablation).
#: Measured comparisons: docs/controllers.md.
PRESETS: dict[str, dict[str, Any]] = {
    "default": {},
    "seed_exact": {
        "forgetting": False,
        "bounds": False,
        "tau_model": "none",
        "inertia_normalised": False,
        "tau_s": 1.0,
    },
    "seed_gravity": {"forgetting": False, "bounds": False, "tau_model": "gravity"},
}


def preset_parameters(preset: str) -> dict[str, Any]:
    """The parameter overrides of ``preset`` (a new dict; see :data:`PRESETS`).

    Raises:
        UnknownNameError: ``preset`` is not a key of :data:`PRESETS`.
    """
    if not isinstance(preset, str) or preset not in PRESETS:
        raise UnknownNameError("preset", str(preset), list(PRESETS))
    return dict(PRESETS[preset])


class AdaptiveImpedanceController(Controller):
    r"""Biomimetic adaptive impedance and feedforward control (the seed, Section III-B).

    **Control law** (joint space, per joint i, Pinocchio order)::

        e = q − q_target,   ė = q̇ − v_des  (v_des = 0 unless given)
        ε = ė + π e                                    sliding error [rad/s]
        K_s = diag(θ_kᵀ g),  K_d = diag(θ_dᵀ g),  v = θ_vᵀ g
        u = K_s e + K_d ė
        τ = τ_model − u − v                            saturated at the effort limits

    ``θ_k, θ_d, θ_v ∈ R^{nv×N}``; ``g ∈ R^N`` is the normalised Gaussian basis at the
    phase ``s`` (``ṡ = −s/τ_s``, s = 1 at reset; :class:`PhaseBasis`).

    **Update laws** (seed Eq. 15, where the rates are called Q_k, Q_d, Q_v), integrated by
    explicit Euler in :meth:`advance`, once per :meth:`compute` with its ``dt``, before the
    torque is formed (the seed's Algorithm 1)::

        θ̇_k,i = rate_k,i ε_i e_i g − γ θ_k,i
        θ̇_d,i = rate_d,i ε_i ė_i g − γ θ_d,i
        θ̇_v,i = rate_v,i ε_i g     − γ θ_v,i
        γ(ε)  = a / (1 + b ‖ε‖²)     (forgetting, Yang et al. 2011; a = 0 ⇒ the seed)

    The phase steps first (``s ← s·exp(−dt/τ_s)``), the weights are updated with the new
    ``g``, and :meth:`gains` forms ``θᵀ g`` with that same ``g``. When ``bounds`` is on,
    every weight is then projected onto ``θ_k ∈ [0, K_max]``, ``θ_d ∈ [0, D_max]``,
    ``|θ_v| ≤ v_max`` (so K_s, K_d and |v| respect the same bounds at every phase, since
    g ≥ 0 and Σ g = 1).

    **Inertia-normalised adaptation** (``inertia_normalised=True``): the rate used at each
    step is ``rate_x,i(q) = rate_x,i · M_ii(q) / m_i`` with ``m_i`` the joint's reference
    inertia (largest M_ii over the poses of :func:`inertia_diagonal`), so the adaptation
    speed follows the inertia the joint moves right now.

    **Stale ramp** (``stale_ramp_time``): while the target watchdog reports stale,
    adaptation is frozen and the scale on K_s, K_d falls by
    ``(1 − stale_gain_floor)·dt/stale_ramp_time`` per step down to ``stale_gain_floor``;
    it rises at the same rate back to 1 once targets are fresh again.

    **Default parameters** (per joint, from the joint model of
    :mod:`~compliant_hand.controllers.gains`: inertia m with armature, plant damping b,
    friction loss, effort limit, control period): initial weights K_s, K_d = the rule's
    defaults at ``ω₀ = 2π·bandwidth_hz``, ζ = 1 (as :class:`FixedImpedanceController`;
    ``m ω₀²``, ``2 ω₀ m`` for an undamped, frictionless joint); ``rate_x = c_x·m_eq`` with
    ``c`` = :data:`DEFAULT_RATE_PER_INERTIA` and ``m_eq = K_s0/ω₀²``; bounds those of
    :func:`~compliant_hand.controllers.gains.gain_bounds`: ``K_max = min(κ m̃/dt²,
    max(effort/0.05 rad, load/0.01 rad))``, ``D_max = 0.5 m̃/dt`` (``m̃ = m + b·dt``),
    ``v_max`` = the effort limit; forgetting ``a = 0.1 1/s``, ``b = 100 s²/rad²``;
    ``tau_model="gravity"``. These are the ``"default"`` preset; :meth:`seed_exact` and
    :data:`PRESETS` give the paper's variant. Why these defaults, with measurements:
    docs/controllers.md.

    Args:
        hand: the hand model (Pinocchio).
        stiffness0: initial θ_k [N m/rad]: scalar, (nv,) (same weight for every basis
            function) or (nv, N); default ``m ω₀²``.
        damping0: initial θ_d [N m s/rad], same shapes; default ``2 ω₀ m``.
        bandwidth_hz: ω₀/2π of the default initial weights [Hz] (default 5).
        feedforward0: initial θ_v [N m], same shapes; default 0.
        rate_k: stiffness adaptation rate per joint [N m rad⁻³] (scalar or (nv,));
            default ``2e4·m_eq,i``.
        rate_d: damping adaptation rate per joint [N m s rad⁻³]; default ``100·m_eq,i``.
        rate_v: feedforward adaptation rate per joint [N m rad⁻¹]; default ``500·m_eq,i``.
        inertia_normalised: scale the rates by ``M_ii(q)/m_i`` every step (default False).
        forgetting: apply γ(ε) (default True).
        forgetting_a: a [1/s] (default 0.1).
        forgetting_b: b [s²/rad²] (default 100).
        bounds: project onto the bounds after every update (default True).
        k_max: K_max per joint [N m/rad]; default as above.
        d_max: D_max per joint [N m s/rad]; default as above.
        v_max: |v| bound per joint [N m]; default the effort limit.
        n_basis: N, number of Gaussians (default 10).
        tau_s: phase time constant τ_s [s] (default 1; the seed's ṡ = −s).
        duration: time span covered by the default centres [s] (default 3 τ_s).
        centres: explicit centres c_n (N,) (phase units).
        widths: explicit widths h_n (N,) [1/phase²].
        freeze_phase: keep s = 1 (open-ended teleoperation).
        stale_ramp_time: the stale ramp's duration [s]; ``None`` (default) disables it.
        stale_gain_floor: the fraction the ramp ends at (0..1, default 0.2).
        control_dt: control period the default bounds are sized for [s] (default 1 ms).
        tau_model: a model-term name or object (default ``"gravity"``; see
            :class:`Controller`).
        **kwargs: the shared :class:`Controller` options: ``pi`` π [1/s] (default 10),
            ``effort_limit`` [N m], ``max_target_velocity`` [rad/s], ``clip_targets``,
            ``stale_after`` [s].
    """

    name = "adaptive"

    def __init__(
        self,
        hand: HandModel,
        *,
        stiffness0: float | npt.ArrayLike | None = None,
        damping0: float | npt.ArrayLike | None = None,
        bandwidth_hz: float = DEFAULT_IMPEDANCE_BANDWIDTH_HZ,
        feedforward0: float | npt.ArrayLike | None = None,
        rate_k: float | npt.ArrayLike | None = None,
        rate_d: float | npt.ArrayLike | None = None,
        rate_v: float | npt.ArrayLike | None = None,
        inertia_normalised: bool = False,
        forgetting: bool = True,
        forgetting_a: float = 0.1,
        forgetting_b: float = 100.0,
        bounds: bool = True,
        k_max: float | npt.ArrayLike | None = None,
        d_max: float | npt.ArrayLike | None = None,
        v_max: float | npt.ArrayLike | None = None,
        n_basis: int = 10,
        tau_s: float = 1.0,
        duration: float | None = None,
        centres: npt.ArrayLike | None = None,
        widths: npt.ArrayLike | float | None = None,
        freeze_phase: bool = False,
        stale_ramp_time: float | None = None,
        stale_gain_floor: float = 0.2,
        control_dt: float = DEFAULT_CONTROL_DT,
        tau_model: str | ModelTerm = "gravity",
        **kwargs,
    ):
        super().__init__(hand, tau_model=tau_model, **kwargs)
        nv = self.nv
        self.basis = PhaseBasis(
            n_basis, tau_s, duration=duration, centres=centres, widths=widths, freeze=freeze_phase
        )
        N = self.basis.n_basis
        self._pack(N)  # the weights and the basis block join the packed state
        self.basis._rehome(self._I[slice(*L.I_BASIS)], self._S[L.S_BASIS_DT : L.S_BASIS_DT + 1], self._G)
        if not bandwidth_hz > 0:
            raise InvalidParameterError(f"bandwidth_hz must be > 0 Hz, got {bandwidth_hz!r}")
        self.bandwidth_hz = float(bandwidth_hz)
        if not (math.isfinite(control_dt) and control_dt > 0):
            raise InvalidParameterError(f"control_dt must be > 0 [s], got {control_dt!r}")
        self.control_dt = float(control_dt)
        jm = self.joint_model(self.control_dt)
        m = jm.inertia
        self.reference_inertia = m
        rule = gain_bounds(jm, gravity_compensated=self.tau_model != "none")
        self.k_max = per_joint(rule.k_max if k_max is None else k_max, nv, "k_max", allow_inf=True)
        self.d_max = per_joint(rule.d_max if d_max is None else d_max, nv, "d_max", allow_inf=True)
        self.v_max = per_joint(self.effort_limit if v_max is None else v_max, nv, "v_max", allow_inf=True)
        limits = GainBounds(self.k_max, self.d_max, self.v_max, rule.k_stability, rule.k_effort)
        defaults = self._default_gains(self.bandwidth_hz, 1.0, self.control_dt, bounds=limits)
        self.default_gains = defaults
        self._theta0 = np.stack(
            [
                self._initial(stiffness0, defaults.stiffness, "stiffness0", N),
                self._initial(damping0, defaults.damping, "damping0", N),
                self._initial(feedforward0, np.zeros(nv), "feedforward0", N, nonneg=False),
            ]
        )  # (3, nv, N)
        m_eq = defaults.equivalent_inertia
        self.equivalent_inertia = m_eq
        c = DEFAULT_RATE_PER_INERTIA
        self.rate_k = per_joint(c["k"] * m_eq if rate_k is None else rate_k, nv, "rate_k")
        self.rate_d = per_joint(c["d"] * m_eq if rate_d is None else rate_d, nv, "rate_d")
        self.rate_v = per_joint(c["v"] * m_eq if rate_v is None else rate_v, nv, "rate_v")
        # (3, nv) blocks of the packed state: base, lo, hi, rates, rates·dt, rates/m (layout.P_*)
        self._pj = self._R[slice(*L.R_ADAPTIVE)].reshape(L.ADAPTIVE_BLOCKS, 3, nv)
        self._rates = self._pj[_RATES]
        self._rates[:] = np.stack([self.rate_k, self.rate_d, self.rate_v])
        self.inertia_normalised = bool(inertia_normalised)
        self._rates_per_m = np.divide(self._rates, m, out=self._pj[_RATES_PER_M], where=m > 0)
        self.forgetting = bool(forgetting)
        if not (
            math.isfinite(forgetting_a)
            and forgetting_a >= 0
            and math.isfinite(forgetting_b)
            and forgetting_b >= 0
        ):
            raise InvalidParameterError(
                "forgetting_a [1/s] and forgetting_b [s^2/rad^2] must be finite and >= 0, "
                f"got {forgetting_a}, {forgetting_b}"
            )
        self.forgetting_a = float(forgetting_a)
        self.forgetting_b = float(forgetting_b)
        self.bounds = bool(bounds)
        self._lo, self._hi = self._pj[_LO], self._pj[_HI]  # (3, nv)
        self._lo[:] = np.stack([np.zeros(nv), np.zeros(nv), -self.v_max])
        self._hi[:] = np.stack([self.k_max, self.d_max, self.v_max])
        if self.bounds:
            self._check_initial_weights()
        if stale_ramp_time is not None and not (math.isfinite(stale_ramp_time) and stale_ramp_time > 0):
            raise InvalidParameterError(f"stale_ramp_time must be > 0 [s] or None, got {stale_ramp_time!r}")
        if not 0.0 <= stale_gain_floor <= 1.0:
            raise InvalidParameterError(f"stale_gain_floor must be in [0, 1], got {stale_gain_floor!r}")
        self.stale_ramp_time = None if stale_ramp_time is None else float(stale_ramp_time)
        self.stale_gain_floor = float(stale_gain_floor)
        # compiled-law state: scale, cached dt, a, b, ramp time, floor; the switches
        ramp = 0.0 if self.stale_ramp_time is None else self.stale_ramp_time
        self._afs, self._aflags = self._S[slice(*L.S_ADAPTIVE)], self._I[slice(*L.I_ADAPTIVE)]
        self._afs[:] = (1.0, math.nan, self.forgetting_a, self.forgetting_b, ramp, self.stale_gain_floor)
        self._aflags[:] = (self.forgetting, self.bounds, self.inertia_normalised, ramp > 0)
        self._delta, self._dlo, self._dhi = self._TH  # θ − base, then its bounds (full shape)
        self._reset()
        self._enable_adaptive_fast(AdaptiveImpedanceController)

    # ------------------------------------------------------------------ presets
    @classmethod
    def seed_exact(cls, hand: HandModel, **overrides: Any) -> AdaptiveImpedanceController:
        """The paper's controller: :data:`PRESETS` ``["seed_exact"]`` plus ``overrides``."""
        return cls(hand, **{**preset_parameters("seed_exact"), **overrides})

    def _check_initial_weights(self) -> None:
        """Raise, naming the joints and values, if an initial weight lies outside its bound."""
        bad = []
        for row, (label, unit) in enumerate(
            (("stiffness0", "N m/rad"), ("damping0", "N m s/rad"), ("feedforward0", "N m"))
        ):
            lo, hi = self._lo[row][:, None], self._hi[row][:, None]
            for i in np.flatnonzero(((self._theta0[row] < lo) | (self._theta0[row] > hi)).any(axis=1)):
                w = self._theta0[row, i]
                bad.append(
                    f"{self.hand.joint_names[i]}: {label} in [{w.min():.4g}, {w.max():.4g}] {unit}, "
                    f"bound [{self._lo[row, i]:.4g}, {self._hi[row, i]:.4g}]"
                )
        if bad:
            raise InvalidParameterError(
                "initial weights must lie within the bounds [0, k_max], [0, d_max], [-v_max, v_max] "
                f"(widen the bounds or pass bounds=False): {'; '.join(bad)}"
            )

    def _initial(self, value, default: np.ndarray, name: str, N: int, nonneg: bool = True) -> np.ndarray:
        nv = self.nv
        if value is None:
            return np.repeat(default[:, None], N, axis=1)
        arr = np.asarray(value, dtype=float)
        if arr.shape == (nv, N):
            if not np.isfinite(arr).all() or (nonneg and (arr < 0).any()):
                raise InvalidParameterError(f"{name} must be finite{' and >= 0' if nonneg else ''}")
            return arr.copy()
        return np.repeat(per_joint(arr, nv, name, nonneg=nonneg)[:, None], N, axis=1)

    # ------------------------------------------------------------------ state
    def _reset(self) -> None:
        # θ = base[:, :, None] + delta. Without forgetting, a per-joint constant initial
        # weight lives in ``base`` so that with zero rates, θᵀg equals it bit for bit (Σg = 1
        # holds only to rounding); the bounds are then applied to delta shifted by base.
        t0 = self._theta0
        base = self._base = self._pj[_BASE]
        if self.forgetting:
            base[:] = 0.0
        else:
            constant = (t0 == t0[:, :, :1]).all(axis=2)
            base[:] = np.where(constant, t0[:, :, 0], 0.0)
        np.subtract(t0, base[:, :, None], out=self._delta)
        # full-shape bounds: same-shape ufuncs are ~4x faster than broadcast ones
        self._dlo[:] = (self._lo - base)[:, :, None]
        self._dhi[:] = (self._hi - base)[:, :, None]
        self._scale = 1.0
        self._drive = np.empty((3, self.nv))
        self._err = np.ones((3, self.nv))  # rows: e, ė, 1
        self._outer = np.empty_like(self._delta)
        self._afs[L.AF_CACHED_DT] = math.nan  # the cached dt of rates·dt
        self.basis.reset()

    @property
    def _scale(self) -> float:
        """The stale ramp's scale on K_s and K_d (1 when the ramp is off or fresh)."""
        return float(self._afs[L.AF_SCALE])

    @_scale.setter
    def _scale(self, value: float) -> None:
        self._afs[L.AF_SCALE] = value

    @property
    def theta(self) -> np.ndarray:
        """Current weights (3, nv, N): θ_k [N m/rad], θ_d [N m s/rad], θ_v [N m] (a copy)."""
        return self._base[:, :, None] + self._delta

    @property
    def theta_k(self) -> np.ndarray:
        """θ_k (nv, N) [N m/rad]."""
        return self.theta[0]

    @property
    def theta_d(self) -> np.ndarray:
        """θ_d (nv, N) [N m s/rad]."""
        return self.theta[1]

    @property
    def theta_v(self) -> np.ndarray:
        """θ_v (nv, N) [N m]."""
        return self.theta[2]

    @property
    def phase(self) -> float:
        """Current phase s (dimensionless, 1 at reset)."""
        return self.basis.s

    def advance(self, e, e_dot, eps, dt, M) -> None:
        """Step the phase, then the weights (with the new g), then the stale-ramp scale.

        Args:
            e: ``q − q_target`` (nv,) [rad].
            e_dot: ``q̇ − v_des`` (nv,) [rad/s].
            eps: sliding error ε (nv,) [rad/s].
            dt: time step [s].
            M: M(q) (nv, nv) [kg m²] (its diagonal scales the rates when inertia-normalised).
        """
        g = self.basis.step(dt)
        ramp = self.stale_ramp_time is not None
        wd = self.watchdog
        frozen = wd.flagged if wd is not None and wd.active and wd.flagged.any() else None
        if frozen is not None:  # the watchdog distrusts these joints' readings: no adaptation
            held = self._delta[:, frozen, :].copy()
        if not (ramp and self.target_filter.stale):
            err, drive = self._err, self._drive
            err[0] = e
            err[1] = e_dot
            np.multiply(err, eps, out=drive)
            if self.inertia_normalised:
                drive *= self._rates_per_m * M.diagonal()
                drive *= dt
            else:
                rates_dt = self._pj[_RATES_DT]
                if self._afs[L.AF_CACHED_DT] != dt:  # cache rates·dt for a constant control period
                    np.multiply(self._rates, dt, out=rates_dt)
                    self._afs[L.AF_CACHED_DT] = dt
                drive *= rates_dt
            delta = self._delta
            if self.forgetting:
                gamma = self.forgetting_a / (1.0 + self.forgetting_b * eps.dot(eps))
                delta *= 1.0 - dt * gamma  # base is zero when forgetting is on
            np.multiply(drive[:, :, None], g, out=self._outer)
            delta += self._outer
            if self.bounds:
                np.maximum(delta, self._dlo, out=delta)
                np.minimum(delta, self._dhi, out=delta)
            if frozen is not None:
                delta[:, frozen, :] = held
        if ramp:
            rate = (1.0 - self.stale_gain_floor) * dt / self.stale_ramp_time
            if self.target_filter.stale:
                self._scale = max(self._scale - rate, self.stale_gain_floor)
            else:
                self._scale = min(self._scale + rate, 1.0)

    def gains(self) -> Gains:
        """``K_s = θ_kᵀ g``, ``K_d = θ_dᵀ g`` (times the stale-ramp scale), ``v = θ_vᵀ g``.

        A pure read at the current phase (new arrays each call): [N m/rad], [N m s/rad], [N m].
        """
        prof = self._delta @ self.basis.g
        prof += self._base
        if self.bounds:  # exact bounds despite rounding in θᵀg
            np.maximum(prof, self._lo, out=prof)
            np.minimum(prof, self._hi, out=prof)
        if self._scale != 1.0:
            prof[:2] *= self._scale
        return _new_gains(Gains, (prof[0], prof[1], prof[2]))  # = Gains(prof[0], prof[1], prof[2])

    def _params(self) -> dict:
        p = {
            "bandwidth_hz": self.bandwidth_hz,
            "stiffness0": self._theta0[0].tolist(),
            "damping0": self._theta0[1].tolist(),
            "feedforward0": self._theta0[2].tolist(),
            "rate_k": self.rate_k.tolist(),
            "rate_d": self.rate_d.tolist(),
            "rate_v": self.rate_v.tolist(),
            "inertia_normalised": self.inertia_normalised,
            "forgetting": self.forgetting,
            "forgetting_a": self.forgetting_a,
            "forgetting_b": self.forgetting_b,
            "bounds": self.bounds,
            "k_max": [float(x) if math.isfinite(x) else None for x in self.k_max],
            "d_max": [float(x) if math.isfinite(x) else None for x in self.d_max],
            "v_max": [float(x) if math.isfinite(x) else None for x in self.v_max],
            "stale_ramp_time": self.stale_ramp_time,
            "stale_gain_floor": self.stale_gain_floor,
            "control_dt": self.control_dt,
            "equivalent_inertia": self.equivalent_inertia.tolist(),
        }
        p.update(self.basis.params())
        return p
