"""Sliding error and the seed's three update laws (Eq. 15), as pure functions.

Notation (per joint i, basis vector g ∈ R^N):

    e = q − q_d,  ė = q̇ − q̇_d,  ε = ė + π e                      (sliding error)
    θ̇_k,i = Q_k,i ε_i e_i g − γ(ε) θ_k,i                         (stiffness)
    θ̇_d,i = Q_d,i ε_i ė_i g − γ(ε) θ_d,i                         (damping)
    θ̇_v,i = Q_v,i ε_i g     − γ(ε) θ_v,i                         (feedforward)
    γ(ε)  = a / (1 + b ‖ε‖²)                                     (forgetting, Yang et al. 2011)

With ``a = 0`` the forgetting term vanishes and the laws are exactly the seed's.
The three parameter matrices are stacked as one array ``theta`` of shape
``(3, nv, N)`` (rows: k, d, v) so one step is a handful of vectorised operations.
"""

from __future__ import annotations

import numpy as np


def sliding_error(e: np.ndarray, e_dot: np.ndarray, pi: float | np.ndarray) -> np.ndarray:
    """``ε = ė + π e`` (nv,) [rad/s]; ``pi`` [1/s] scalar or (nv,)."""
    return e_dot + pi * e


def forgetting_factor(eps: np.ndarray, a: float, b: float) -> float:
    """``γ(ε) = a / (1 + b ‖ε‖²)`` [1/s]; ``a`` [1/s], ``b`` [s²/rad²]."""
    return a / (1.0 + b * float(eps @ eps))


def update_rates(
    e: np.ndarray,
    e_dot: np.ndarray,
    eps: np.ndarray,
    g: np.ndarray,
    Q: np.ndarray,
) -> np.ndarray:
    """Adaptation drive of the three laws without forgetting, ``(3, nv, N)``.

    Args:
        e: joint error (nv,) [rad].
        e_dot: joint velocity error (nv,) [rad/s].
        eps: sliding error (nv,) [rad/s].
        g: basis vector (N,).
        Q: gains (3, nv): rows Q_k [N m rad⁻³], Q_d [N m s rad⁻³], Q_v [N m rad⁻¹]
            (possibly already scaled by M_ii for inertia-normalised adaptation).

    Returns:
        ``[Q_k ε e g, Q_d ε ė g, Q_v ε g]`` per joint, shape (3, nv, N), the units of
        θ̇_k [N m rad⁻¹ s⁻¹], θ̇_d [N m rad⁻¹], θ̇_v [N m s⁻¹].
    """
    drive = np.empty((3, e.shape[0]))
    drive[0] = eps * e
    drive[1] = eps * e_dot
    drive[2] = eps
    drive *= Q
    return drive[:, :, None] * g


def update_step(
    theta: np.ndarray,
    e: np.ndarray,
    e_dot: np.ndarray,
    eps: np.ndarray,
    g: np.ndarray,
    Q: np.ndarray,
    dt: float,
    gamma: float = 0.0,
) -> np.ndarray:
    """One explicit-Euler step of the three laws: ``θ + dt (drive − γ θ)`` (new array).

    Args:
        theta: stacked parameters (3, nv, N): θ_k [N m/rad], θ_d [N m s/rad], θ_v [N m].
        e: joint error (nv,) [rad].
        e_dot: joint velocity error (nv,) [rad/s].
        eps: sliding error (nv,) [rad/s].
        g: basis vector (N,).
        Q: gains (3, nv), see :func:`update_rates`.
        dt: step [s].
        gamma: forgetting factor γ(ε) [1/s] (0: the seed's laws).
    """
    out = theta * (1.0 - dt * gamma) if gamma else theta.copy()
    out += dt * update_rates(e, e_dot, eps, g, Q)
    return out


def project(
    theta: np.ndarray, lower: np.ndarray, upper: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """Euclidean projection of ``theta`` onto the box ``[lower, upper]`` (broadcast, e.g. (3, nv, 1)).

    Because ``g ≥ 0`` and ``Σ g = 1``, every profile ``θᵀ g`` is a convex combination of
    its weights, so a box on the weights bounds the profile at *every* phase:
    ``K_s ∈ [0, K_max]``, ``K_d ∈ [0, D_max]``, ``|v| ≤ v_max``.
    """
    return np.clip(theta, lower, upper, out=out)


def profiles(theta: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``θᵀ g`` for the three profiles, (3, nv): rows K_s diag, K_d diag, v."""
    return theta @ g
