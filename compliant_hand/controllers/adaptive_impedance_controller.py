"""The seed's biomimetic adaptive impedance + feedforward controller (Section III-B)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from compliant_hand.controllers.basis import PhaseBasis
from compliant_hand.controllers.controller import (
    DEFAULT_CONTROL_DT,
    Controller,
    inertia_diagonal,
    pd_gains,
    per_joint,
)
from compliant_hand.controllers.fixed_impedance_controller import DEFAULT_IMPEDANCE_BANDWIDTH_HZ
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.hand_model import HandModel

#: Adaptation rates per unit joint inertia (Q_x,i = c_x · m_i, m_i the largest M_ii):
#: c_k [rad⁻³ s⁻²], c_d [s⁻¹ rad⁻³], c_v [s⁻² rad⁻¹]. See the class docstring.
DEFAULT_Q_PER_INERTIA = {"k": 2.0e4, "d": 100.0, "v": 500.0}
#: Bandwidth defining the stiffness bound K_max = m (2π·40 Hz)² [Hz] (ω·dt ≈ 0.25 at 1 kHz).
BOUND_BANDWIDTH_HZ = 40.0
#: Error at which the stiffness bound alone would saturate the motor [rad].
BOUND_SATURATION_ERROR = 0.05


class AdaptiveImpedanceController(Controller):
    r"""Biomimetic adaptive impedance and feedforward control (the seed, Section III-B).

    **Control law** (joint space, per joint i, Pinocchio order)::

        e = q − q_d,    ė = q̇ − q̇_d  (q̇_d = 0 unless given)
        ε = ė + π e                                    sliding error [rad/s]
        K_s = diag(θ_kᵀ g),  K_d = diag(θ_dᵀ g),  v = θ_vᵀ g
        u = K_s e + K_d ė
        τ = τ_model − u − v                            saturated at the effort limits

    ``θ_k, θ_d, θ_v ∈ R^{nv×N}``; ``g ∈ R^N`` is the normalised Gaussian basis at the
    phase ``s`` (``ṡ = −s/τ_s``, s = 1 at reset; :class:`PhaseBasis`).

    **Update laws** (seed Eq. 15), integrated by explicit Euler once per :meth:`compute`
    with its ``dt``, before the torque is formed (the seed's Algorithm 1)::

        θ̇_k,i = Q_k,i ε_i e_i g − γ θ_k,i
        θ̇_d,i = Q_d,i ε_i ė_i g − γ θ_d,i
        θ̇_v,i = Q_v,i ε_i g     − γ θ_v,i
        γ(ε)  = a / (1 + b ‖ε‖²)     (forgetting, Yang et al. 2011; a = 0 ⇒ the seed)

    followed, when ``bounds`` is on, by the projection of every weight onto
    ``θ_k ∈ [0, K_max]``, ``θ_d ∈ [0, D_max]``, ``|θ_v| ≤ v_max`` (so K_s, K_d and |v|
    respect the same bounds at every phase, since g ≥ 0 and Σ g = 1).

    **Inertia-normalised adaptation** (``inertia_normalised=True``): the rate actually
    used at each step is ``Q_x,i(q) = Q_x,i · M_ii(q) / m_i`` with ``m_i`` the joint's
    reference inertia (largest M_ii over the poses of :func:`inertia_diagonal`), so the
    adaptation speed follows the inertia the joint moves right now, and one set of
    per-inertia constants (``DEFAULT_Q_PER_INERTIA``) serves a 2 g phalanx and a wrist.

    **Model term** ``tau_model``: ``"none"`` (the seed), ``"gravity"`` (g(q)) or
    ``"reference_dynamics"`` (``M q̈_r + C(q, q̇) q̇_r + g``, ``q̇_r = q̇_d − π e``,
    ``q̈_r = q̈_d − π ė``). The cost ``J_e = ½ εᵀ M(q) ε`` is returned every step.

    **Default gains** (per joint from M(q)'s diagonal m_i, armature included): initial
    weights K_s = m ω₀², K_d = 2 ω₀ m with ω₀ = 2π·5 Hz (critically damped, as
    :class:`FixedImpedanceController`); ``Q_k = 2e4·m``, ``Q_d = 100·m``, ``Q_v = 500·m``
    (with π = 10 1/s a constant error is integrated into the feedforward with a time
    constant of about 0.5 s, and a 0.1 rad error doubles the stiffness in ~1 s); bounds
    ``K_max = min(m (2π·40 Hz)², effort/0.05 rad)``, ``D_max = 0.5 m/dt`` (keeps the
    explicit 1 kHz loop far from its damping limit ``D dt/m < 2``), ``v_max`` = the effort
    limit.

    **Presets.** :meth:`seed_exact` reproduces the paper: no forgetting, no bounds,
    ``tau_model="none"``, fixed Q, ``τ_s = 1 s``. The constructor's defaults are the
    preset we ship (``"default"`` in the registry): ``tau_model="gravity"``, bounds on,
    forgetting on (a = 0.1 1/s, b = 100 s²/rad²). Why, from what we measured (1 kHz
    MuJoCo plant, default gains): on the pendulum twin held at (0.5, −0.3) rad the seed's
    variant sags by 4e-3 rad for the first ~3 s, because each basis function's feedforward
    weight starts at zero and must be relearned as the phase moves on (3e-5 rad once the
    phase has passed the last centre, at 5 s), whereas with gravity compensation the error
    is 0 from the first step. On the Shadow hand reaching a half-closed pose
    (``examples/shadow_adaptive_reach.py``) the max joint error after 1 / 2 / 3 s is
    4.4e-2 / 3.4e-2 / 3.3e-2 rad for ``seed_exact`` (it plateaus), 1.2e-2 / 3.5e-3 / 1.9e-4
    rad for the default, 2.0e-1 / 3.3e-2 / 5.5e-3 rad for the fixed-gain baseline. Without a
    model term, forgetting would leave a steady error ∝ γ; with it, forgetting only unlearns
    what the model already explains. Bounds keep K_s below the stability limit of the 1 kHz
    explicit loop and the feedforward within the motor's range during long contacts, where
    the seed's laws wind up without limit.

    Args:
        hand: the hand model (Pinocchio).
        stiffness0: initial θ_k [N m/rad]: scalar, (nv,) (same weight for every basis
            function) or (nv, N); default ``m ω₀²``.
        damping0: initial θ_d [N m s/rad], same shapes; default ``2 ω₀ m``.
        bandwidth_hz: ω₀/2π of the default initial weights [Hz] (default 5, as the fixed
            baseline's default; the task configs set it from the gain sweep).
        feedforward0: initial θ_v [N m], same shapes; default 0.
        q_k: Q_k per joint [N m rad⁻³] (scalar or (nv,)); default ``2e4·m_i``.
        q_d: Q_d per joint [N m s rad⁻³]; default ``100·m_i``.
        q_v: Q_v per joint [N m rad⁻¹]; default ``500·m_i``.
        inertia_normalised: scale Q by ``M_ii(q)/m_i`` every step (default False).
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
        stale_ramp_time: when the target watchdog reports stale, ramp K_s and K_d down to
            ``stale_gain_floor`` of their value over this time [s] and freeze adaptation;
            ``None`` (default) disables the ramp.
        stale_gain_floor: the fraction the ramp ends at (0..1, default 0.2).
        control_dt: control period the default bounds are sized for [s] (default 1 ms).
        tau_model: ``"none"`` | ``"gravity"`` | ``"reference_dynamics"`` (default gravity).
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
        q_k: float | npt.ArrayLike | None = None,
        q_d: float | npt.ArrayLike | None = None,
        q_v: float | npt.ArrayLike | None = None,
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
        tau_model: str = "gravity",
        **kwargs,
    ):
        super().__init__(hand, tau_model=tau_model, **kwargs)
        nv = self.nv
        self.basis = PhaseBasis(
            n_basis, tau_s, duration=duration, centres=centres, widths=widths, freeze=freeze_phase
        )
        N = self.basis.n_basis
        m = inertia_diagonal(hand)
        self.reference_inertia = m
        if not bandwidth_hz > 0:
            raise InvalidParameterError(f"bandwidth_hz must be > 0 Hz, got {bandwidth_hz!r}")
        self.bandwidth_hz = float(bandwidth_hz)
        k0, d0 = pd_gains(m, self.bandwidth_hz, 1.0)
        self._theta0 = np.stack(
            [
                self._initial(stiffness0, k0, "stiffness0", N),
                self._initial(damping0, d0, "damping0", N),
                self._initial(feedforward0, np.zeros(nv), "feedforward0", N, nonneg=False),
            ]
        )  # (3, nv, N)
        c = DEFAULT_Q_PER_INERTIA
        self.q_k = per_joint(c["k"] * m if q_k is None else q_k, nv, "q_k")
        self.q_d = per_joint(c["d"] * m if q_d is None else q_d, nv, "q_d")
        self.q_v = per_joint(c["v"] * m if q_v is None else q_v, nv, "q_v")
        self._Q = np.stack([self.q_k, self.q_d, self.q_v])  # (3, nv)
        self.inertia_normalised = bool(inertia_normalised)
        self._Q_per_m = np.divide(self._Q, m, out=np.zeros_like(self._Q), where=m > 0)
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
        if not (math.isfinite(control_dt) and control_dt > 0):
            raise InvalidParameterError(f"control_dt must be > 0 [s], got {control_dt!r}")
        self.control_dt = float(control_dt)
        self.bounds = bool(bounds)
        w = 2 * math.pi * BOUND_BANDWIDTH_HZ
        kmax_default = np.minimum(m * w * w, self.effort_limit / BOUND_SATURATION_ERROR)
        self.k_max = per_joint(kmax_default if k_max is None else k_max, nv, "k_max", allow_inf=True)
        self.d_max = per_joint(
            0.5 * m / self.control_dt if d_max is None else d_max, nv, "d_max", allow_inf=True
        )
        self.v_max = per_joint(self.effort_limit if v_max is None else v_max, nv, "v_max", allow_inf=True)
        self._lo = np.stack([np.zeros(nv), np.zeros(nv), -self.v_max])  # (3, nv)
        self._hi = np.stack([self.k_max, self.d_max, self.v_max])
        if self.bounds and (
            (self._theta0 < self._lo[:, :, None]).any() or (self._theta0 > self._hi[:, :, None]).any()
        ):
            raise InvalidParameterError(
                "initial weights (stiffness0, damping0, feedforward0) must lie within the bounds "
                "[0, k_max], [0, d_max], [-v_max, v_max]; widen the bounds or pass bounds=False"
            )
        if stale_ramp_time is not None and not (math.isfinite(stale_ramp_time) and stale_ramp_time > 0):
            raise InvalidParameterError(f"stale_ramp_time must be > 0 [s] or None, got {stale_ramp_time!r}")
        if not 0.0 <= stale_gain_floor <= 1.0:
            raise InvalidParameterError(f"stale_gain_floor must be in [0, 1], got {stale_gain_floor!r}")
        self.stale_ramp_time = None if stale_ramp_time is None else float(stale_ramp_time)
        self.stale_gain_floor = float(stale_gain_floor)
        self._reset()

    # ------------------------------------------------------------------ presets
    @classmethod
    def seed_exact(cls, hand: HandModel, **overrides) -> AdaptiveImpedanceController:
        """The paper's controller exactly: no forgetting, no bounds, no model term, fixed Q, τ_s = 1 s."""
        params: dict[str, Any] = {
            "forgetting": False,
            "bounds": False,
            "tau_model": "none",
            "inertia_normalised": False,
            "tau_s": 1.0,
        }
        params.update(overrides)
        return cls(hand, **params)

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
        # weight lives in ``base`` so that with Q = 0, θᵀg equals it bit for bit (Σg = 1
        # holds only to rounding); the bounds are then applied to delta shifted by base.
        t0 = self._theta0
        if self.forgetting:
            self._base = np.zeros(t0.shape[:2])
        else:
            constant = (t0 == t0[:, :, :1]).all(axis=2)
            self._base = np.where(constant, t0[:, :, 0], 0.0)
        self._delta = t0 - self._base[:, :, None]
        shape = t0.shape  # full-shape bounds: same-shape ufuncs are ~4x faster than broadcast ones
        self._dlo = np.ascontiguousarray(np.broadcast_to((self._lo - self._base)[:, :, None], shape))
        self._dhi = np.ascontiguousarray(np.broadcast_to((self._hi - self._base)[:, :, None], shape))
        self._scale = 1.0
        self._drive = np.empty((3, self.nv))
        self._err = np.ones((3, self.nv))  # rows: e, ė, 1
        self._outer = np.empty_like(self._delta)
        self._qdt_dt = None
        self.basis.reset()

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
        """Current phase s."""
        return self.basis.s

    def _gains(self, e, e_dot, eps, dt, M):
        g = self.basis.step(dt)
        if not (self.stale_ramp_time is not None and self.target_filter.stale):
            err, drive = self._err, self._drive
            err[0] = e
            err[1] = e_dot
            np.multiply(err, eps, out=drive)
            if self.inertia_normalised:
                drive *= self._Q_per_m * M.diagonal()
                drive *= dt
            else:
                if self._qdt_dt != dt:  # cache Q·dt for a constant control period
                    self._qdt = self._Q * dt
                    self._qdt_dt = dt
                drive *= self._qdt
            delta = self._delta
            if self.forgetting:
                gamma = self.forgetting_a / (1.0 + self.forgetting_b * eps.dot(eps))
                delta *= 1.0 - dt * gamma  # base is zero when forgetting is on
            np.multiply(drive[:, :, None], g, out=self._outer)
            delta += self._outer
            if self.bounds:
                np.maximum(delta, self._dlo, out=delta)
                np.minimum(delta, self._dhi, out=delta)
        prof = self._delta @ g
        prof += self._base
        if self.bounds:  # exact bounds despite rounding in θᵀg
            np.maximum(prof, self._lo, out=prof)
            np.minimum(prof, self._hi, out=prof)
        if self.stale_ramp_time is not None:
            rate = (1.0 - self.stale_gain_floor) * dt / self.stale_ramp_time
            if self.target_filter.stale:
                self._scale = max(self._scale - rate, self.stale_gain_floor)
            else:
                self._scale = min(self._scale + rate, 1.0)
            if self._scale != 1.0:
                prof[:2] *= self._scale
        return prof[0], prof[1], prof[2]

    def _params(self) -> dict:
        p = {
            "bandwidth_hz": self.bandwidth_hz,
            "stiffness0": self._theta0[0].tolist(),
            "damping0": self._theta0[1].tolist(),
            "feedforward0": self._theta0[2].tolist(),
            "q_k": self.q_k.tolist(),
            "q_d": self.q_d.tolist(),
            "q_v": self.q_v.tolist(),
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
        }
        p.update(self.basis.params())
        return p
