"""Reference implementation of the adaptive controller's law, for tests only.

The controller (:class:`~compliant_hand.controllers.AdaptiveImpedanceController`) runs an
in-place fast path; these pure functions state the same law readably, and
tests/test_adaptation.py checks that both agree.

Notation (per joint i, basis vector g ∈ R^N):

    e = q − q_target,  ė = q̇ − v_des,  ε = ė + π e                 (sliding error)
    θ̇_k,i = rate_k,i ε_i e_i g − γ(ε) θ_k,i                       (stiffness)
    θ̇_d,i = rate_d,i ε_i ė_i g − γ(ε) θ_d,i                       (damping)
    θ̇_v,i = rate_v,i ε_i g     − γ(ε) θ_v,i                       (feedforward)
    γ(ε)  = a / (1 + b ‖ε‖²)                                      (forgetting, Yang et al. 2011)

With ``a = 0`` the forgetting term vanishes and the laws are exactly the seed's. The
three parameter matrices are stacked as one array ``theta`` of shape ``(3, nv, N)``
(rows: k, d, v).
"""

from __future__ import annotations

import numpy as np


def sliding_error(e: np.ndarray, e_dot: np.ndarray, pi: float | np.ndarray) -> np.ndarray:
    """``ε = ė + π e`` (nv,) [rad/s]; ``pi`` [1/s] scalar or (nv,)."""
    return e_dot + pi * e


def forgetting_factor(eps: np.ndarray, a: float, b: float) -> float:
    """``γ(ε) = a / (1 + b ‖ε‖²)`` [1/s]; ``a`` [1/s], ``b`` [s²/rad²]."""
    return a / (1.0 + b * float(eps @ eps))


def update_rates(e, e_dot, eps, g, rates) -> np.ndarray:
    """Adaptation drive of the three laws without forgetting, ``(3, nv, N)``.

    ``rates`` (3, nv): rows rate_k [N m rad⁻³], rate_d [N m s rad⁻³], rate_v [N m rad⁻¹]
    (already scaled by M_ii/m_i for inertia-normalised adaptation). Returns
    ``[rate_k ε e g, rate_d ε ė g, rate_v ε g]`` per joint.
    """
    drive = np.stack([eps * e, eps * e_dot, eps]) * rates
    return drive[:, :, None] * g


def update_step(theta, e, e_dot, eps, g, rates, dt, gamma=0.0) -> np.ndarray:
    """One explicit-Euler step of the three laws: ``θ + dt (drive − γ θ)`` (new array)."""
    out = theta * (1.0 - dt * gamma) if gamma else theta.copy()
    out += dt * update_rates(e, e_dot, eps, g, rates)
    return out


def project(theta, lower, upper, out=None) -> np.ndarray:
    """Euclidean projection of ``theta`` onto the box ``[lower, upper]`` (broadcast, e.g. (3, nv, 1)).

    Because ``g ≥ 0`` and ``Σ g = 1``, every profile ``θᵀ g`` is a convex combination of
    its weights, so a box on the weights bounds the profile at *every* phase.
    """
    return np.clip(theta, lower, upper, out=out)


def profiles(theta: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``θᵀ g`` for the three profiles, (3, nv): rows K_s diag, K_d diag, v."""
    return theta @ g


def controller_step(
    theta,
    e,
    e_dot,
    eps,
    g,
    *,
    rates,
    dt,
    M_diag,
    reference_inertia,
    inertia_normalised,
    forgetting,
    a,
    b,
    bounds,
    lower,
    upper,
):
    """The adaptive controller's whole weight step and gains, readably.

    Returns ``(theta_new, gains)`` with gains (3, nv) = K_s, K_d, v (no stale ramp).
    ``lower``/``upper`` are (3, nv) bounds.
    """
    if inertia_normalised:
        rates = rates * M_diag / reference_inertia
    gamma = forgetting_factor(eps, a, b) if forgetting else 0.0
    new = update_step(theta, e, e_dot, eps, g, rates, dt, gamma)
    if bounds:
        new = project(new, lower[:, :, None], upper[:, :, None])
    prof = profiles(new, g)
    if bounds:
        prof = np.clip(prof, lower, upper)
    return new, prof
