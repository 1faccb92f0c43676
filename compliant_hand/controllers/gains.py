"""Default gains and bounds from the whole joint model (docs/controllers.md, "The gain rule").

Per joint i the rule reads the joint model (:class:`JointModel`): the inertia m (largest
M_ii over a fixed set of poses, armature included) and the smallest one m_min, the viscous
damping b the plant applies, the friction loss f, the effort limit E, the static load a
controller without a gravity term must hold (largest |g_i| over the poses) and the control
period dt. The closed loop of a joint under
``τ = −K_s e − K_d ė`` is ``m s² + (b + K_d) s + K_s``.

* **Bounds** (:func:`gain_bounds`), with ``m̃ = m_min + b·dt`` the inertia one control
  period sees (the plant's damping acts like ``b·dt`` of extra inertia over a step):
  explicit-loop stability ``K ≤ κ m̃/dt²`` (κ = 1/4: ``ω·dt ≤ 0.5`` for an undamped joint)
  and ``K_d ≤ ½ m̃/dt``; effort ``K ≤ max(E/e_sat, load/e_f)`` (a 0.05 rad error saturates
  the motor, unless the static load needs more to be held within e_f = 0.01 rad).
* **Defaults** (:func:`default_gains`) for bandwidth ω = 2π·f and damping ratio ζ, with σ
  the slowest decay rate of the nominal loop (ω for ζ = 1):
  ``K_s = clip(max(m ω², σ(b − m σ), load/e_f), ≤ K_max)`` and
  ``K_d = clip(2 ζ √(m K_s) − b, 0, D_max)``. The physical damping counts: a joint the plant
  damps heavily gets the stiffness that gives the loop the stated bandwidth, not m ω².

Where a bound cuts a target, the bound wins and :class:`GainLimitWarning` names the joints
and the values.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from compliant_hand.hand_model import HandModel

DEFAULT_CONTROL_DT = 0.001  # [s]: the rate every project plant runs at, used to derive default gains
#: κ of the stiffness bound K ≤ κ m̃/dt² (ω·dt ≤ 0.5 for an undamped joint).
STABILITY_KAPPA = 0.25
#: The damping bound K_d ≤ DAMPING_STABILITY · m̃/dt.
DAMPING_STABILITY = 0.5
#: Error at which the stiffness bound alone saturates the motor [rad].
SATURATION_ERROR = 0.05
#: Where the damping bound binds, the heaviest pose may be damped down to this fraction of ζ.
DAMPED_FRACTION = 0.5
#: The error within which the default stiffness holds the static load (friction, and gravity
#: without a gravity term) [rad].
LOAD_TOLERANCE = 0.01


class GainLimitWarning(UserWarning):
    """A default gain was cut by its bound (the message names the joints and the values)."""


#: Seeded random poses added to the fixed ones when sizing gains.
N_RANDOM_POSES = 24


def inertia_diagonal(hand: HandModel) -> np.ndarray:
    """Largest diagonal of M(q) over a fixed set of configurations (nv,) [kg m²].

    The set (:func:`sizing_poses`) is the neutral pose, both joint-limit corners, their
    midpoint and 24 seeded random poses (finite limits; ±π where a joint has none), so gains
    derived from it are sized for the heaviest pose each joint sees. Armature is included
    (it is part of Pinocchio's M). The hand's state is restored.
    """
    return _pose_extremes(hand)[0]


def sizing_poses(hand: HandModel) -> list[np.ndarray]:
    """The configurations the gain rule evaluates M and g at (a fixed, seeded set)."""
    lo, hi = hand.lower, hand.upper
    lo = np.where(np.isfinite(lo), lo, -math.pi)
    hi = np.where(np.isfinite(hi), hi, math.pi)
    rng = np.random.default_rng(0)
    corners = [hand.neutral(), np.clip(lo, -10, 10), np.clip(hi, -10, 10), 0.5 * (lo + hi)]
    return corners + [rng.uniform(lo, hi) for _ in range(N_RANDOM_POSES)]


def _pose_extremes(hand: HandModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(largest M_ii, smallest apparent inertia 1/(M⁻¹)_ii, largest |g_i|) over :func:`sizing_poses`."""
    m = np.zeros(hand.nv)
    m_min = np.full(hand.nv, np.inf)
    g = np.zeros(hand.nv)
    saved_q, saved_v = hand.q.copy(), hand.v.copy()
    for q in sizing_poses(hand):
        hand.update(q)
        M = hand.mass_matrix()
        m = np.maximum(m, np.diag(M))
        # apparent inertia 1/(M⁻¹)_ii: what joint i shows when the others move freely
        m_min = np.minimum(m_min, 1.0 / np.diag(np.linalg.inv(M)))
        g = np.maximum(g, np.abs(hand.gravity()))
    hand.update(saved_q, saved_v)
    return m, m_min, g


@dataclass(frozen=True)
class JointModel:
    """What the gain rule reads of each joint ((nv,) arrays, Pinocchio order).

    Attributes:
        names: joint names.
        inertia: m, largest M_ii over :func:`sizing_poses` [kg m²].
        inertia_min: m_min, the smallest apparent inertia ``1/(M⁻¹)_ii`` over the same poses
            (what the joint shows when the others move freely: a coupled mode can be much
            lighter than M_ii) [kg m²].
        damping: b, viscous damping the plant applies [N m s/rad].
        friction: f, Coulomb friction loss [N m].
        gravity: largest |g_i| over the same poses [N m].
        effort: E, effort limit [N m] (inf: none).
        control_dt: the control period [s].
    """

    names: tuple[str, ...]
    inertia: np.ndarray
    inertia_min: np.ndarray
    damping: np.ndarray
    friction: np.ndarray
    gravity: np.ndarray
    effort: np.ndarray
    control_dt: float

    @property
    def step_inertia(self) -> np.ndarray:
        """m̃ = m_min + b·dt: the inertia one control period sees [kg m²]."""
        return self.inertia_min + self.damping * self.control_dt

    def load(self, gravity_compensated: bool) -> np.ndarray:
        """The static torque the stiffness must hold: f, plus |g| without a gravity term [N m]."""
        return self.friction if gravity_compensated else self.friction + self.gravity


def joint_model(
    hand: HandModel, control_dt: float = DEFAULT_CONTROL_DT, effort_limit: np.ndarray | None = None
) -> JointModel:
    """The :class:`JointModel` of ``hand`` at control period ``control_dt`` [s]."""
    if not (math.isfinite(control_dt) and control_dt > 0):
        raise ValueError(f"control_dt must be > 0 [s], got {control_dt!r}")
    m, m_min, g = _pose_extremes(hand)
    effort = hand.effort_limit if effort_limit is None else np.asarray(effort_limit, dtype=float)
    friction = np.maximum(hand.friction, 0.0)
    return JointModel(hand.joint_names, m, m_min, hand.damping, friction, g, effort, float(control_dt))


@dataclass(frozen=True)
class GainBounds:
    """The bounds every default respects ((nv,) arrays).

    Attributes:
        k_max: ``min(k_stability, k_effort)`` [N m/rad].
        d_max: ``½ m̃/dt`` [N m s/rad].
        v_max: the effort limit (bound of the adaptive feedforward) [N m].
        k_stability: ``κ m̃/dt²`` [N m/rad].
        k_effort: ``max(E/e_sat, load/e_f)`` [N m/rad].
    """

    k_max: np.ndarray
    d_max: np.ndarray
    v_max: np.ndarray
    k_stability: np.ndarray
    k_effort: np.ndarray


def gain_bounds(jm: JointModel, *, gravity_compensated: bool = True) -> GainBounds:
    """The stability and effort bounds of the module docstring."""
    mt = jm.step_inertia
    dt = jm.control_dt
    k_stab = STABILITY_KAPPA * mt / dt**2
    with np.errstate(invalid="ignore"):
        k_eff = np.maximum(jm.effort / SATURATION_ERROR, jm.load(gravity_compensated) / LOAD_TOLERANCE)
    return GainBounds(np.minimum(k_stab, k_eff), DAMPING_STABILITY * mt / dt, jm.effort.copy(), k_stab, k_eff)


def decay_rate(bandwidth_hz: float | np.ndarray, damping_ratio: float) -> np.ndarray:
    """σ, the slowest decay rate of ``s² + 2ζω s + ω²`` [1/s]: ``ω(ζ − √(ζ²−1))`` (ζ ≥ 1), ``ζω`` below."""
    w = 2.0 * math.pi * np.asarray(bandwidth_hz, dtype=float)
    z = float(damping_ratio)
    return w * (z - math.sqrt(z * z - 1.0)) if z >= 1.0 else z * w


@dataclass(frozen=True)
class DefaultGains:
    """The result of :func:`default_gains`.

    Attributes:
        stiffness: K_s (nv,) [N m/rad].
        damping: K_d (nv,) [N m s/rad].
        bounds: the :class:`GainBounds` they respect.
        equivalent_inertia: ``K_s/ω²`` (nv,) [kg m²], the inertia a pure-inertia joint
            would need for these gains at ω: what the adaptive rates are scaled by.
        target_stiffness: K_s before the bounds (nv,) [N m/rad].
        limited: one line per joint whose target a bound cut.
    """

    stiffness: np.ndarray
    damping: np.ndarray
    bounds: GainBounds
    equivalent_inertia: np.ndarray
    target_stiffness: np.ndarray
    limited: tuple[str, ...]


def default_gains(
    jm: JointModel,
    bandwidth_hz: float | np.ndarray,
    damping_ratio: float = 1.0,
    *,
    gravity_compensated: bool = True,
    bounds: GainBounds | None = None,
) -> DefaultGains:
    """Per-joint K_s, K_d for ``bandwidth_hz`` [Hz] and ``damping_ratio`` (the module's rule).

    Args:
        jm: the joint model.
        bandwidth_hz: the closed loop's bandwidth (scalar or (nv,)) [Hz].
        damping_ratio: ζ (> 0).
        gravity_compensated: the controller's model term cancels gravity (else the
            stiffness also holds the largest gravity torque within e_f).
        bounds: bounds to respect instead of :func:`gain_bounds` (e.g. a user's k_max).
    """
    if bounds is None:
        bounds = gain_bounds(jm, gravity_compensated=gravity_compensated)
    m, b = jm.inertia, jm.damping
    w = 2.0 * math.pi * np.broadcast_to(np.asarray(bandwidth_hz, dtype=float), m.shape)
    sigma = np.broadcast_to(decay_rate(bandwidth_hz, damping_ratio), m.shape)
    dynamic = np.maximum(m * w * w, sigma * (b - m * sigma))
    target = np.maximum(dynamic, jm.load(gravity_compensated) / LOAD_TOLERANCE)
    # the stiffest loop the damping bound still damps to ζ/2 at the heaviest pose
    k_damped = (bounds.d_max + b) ** 2 / ((DAMPED_FRACTION * damping_ratio) ** 2 * 4.0 * m)
    k = np.minimum(np.minimum(target, bounds.k_max), k_damped)
    d_target = np.maximum(2.0 * damping_ratio * np.sqrt(m * k) - b, 0.0)
    d = np.minimum(d_target, bounds.d_max)
    limited = []
    for i in np.flatnonzero((target > k) | (d_target > bounds.d_max)):
        parts = []
        if target[i] > k[i]:
            if k[i] < bounds.k_max[i]:
                which = "damping"
            elif bounds.k_max[i] >= bounds.k_stability[i]:
                which = "explicit-loop stability"
            elif bounds.k_max[i] >= bounds.k_effort[i]:
                which = "effort"
            else:
                which = "the given k_max"
            parts.append(f"K_s {target[i]:.4g} -> {k[i]:.4g} N m/rad ({which} bound)")
        if d_target[i] > bounds.d_max[i] and not np.isclose(d_target[i], bounds.d_max[i], rtol=1e-9):
            parts.append(f"K_d {d_target[i]:.4g} -> {d[i]:.4g} N m s/rad (stability bound)")
        if parts:
            limited.append(f"{jm.names[i]}: {', '.join(parts)}")
    return DefaultGains(k, d, bounds, k / (w * w), target, tuple(limited))


def warn_limited(gains: DefaultGains, who: str, control_dt: float, stacklevel: int = 3) -> None:
    """Issue one :class:`GainLimitWarning` listing ``gains.limited`` (nothing when empty)."""
    if gains.limited:
        warnings.warn(
            f"{who}: default gains cut by their bounds at control_dt={control_dt:g} s "
            f"(the bound wins): {'; '.join(gains.limited)}",
            GainLimitWarning,
            stacklevel=stacklevel,
        )
