"""The controller interface shared by the adaptive controller and both baselines.

Every controller maps a joint state and a joint target to a torque through the same
pipeline, implemented once here so that the comparison between controllers is fair:

1. ``dt`` and the state are validated (a non-finite ``q`` or ``v`` raises
   :class:`~compliant_hand.exceptions.InvalidStateError`; no torque is produced).
2. :class:`~compliant_hand.controllers.safety.TargetFilter` turns the raw ``q_des``
   (possibly NaN, out of limits, jumping) into a safe target.
3. ``e = q − q_d``, ``ė = q̇ − q̇_d`` (``q̇_d = 0`` unless given), ``ε = ė + π e``.
4. The subclass supplies the per-joint stiffness ``K_s``, damping ``K_d`` and
   feedforward ``v`` (:meth:`Controller._gains`), and the base computes
   ``τ = τ_model − K_s e − K_d ė − v`` with the selected model term.
5. ``τ`` is saturated at the effort limits (saturations are counted).

The tracking cost ``J_e = ½ εᵀ M(q) ε`` [J] is computed and returned every step.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar, NamedTuple

import numpy as np
import numpy.typing as npt

from compliant_hand.controllers.safety import TargetFilter, per_joint
from compliant_hand.exceptions import InvalidParameterError, InvalidStateError, UnknownNameError
from compliant_hand.hand_model import HandModel

TAU_MODELS = ("none", "gravity", "reference_dynamics")
DEFAULT_CONTROL_DT = 0.001  # [s]: the rate every project plant runs at, used to derive default gains


class ControlOutput(NamedTuple):
    """Result of one :meth:`Controller.compute` call (arrays are (nv,), Pinocchio order).

    Arrays are owned by the caller, except that constant gains of the baselines are shared
    read-only arrays.

    Attributes:
        tau: joint torque to apply, saturated at the effort limits [N m].
        stiffness: diagonal of K_s used this step [N m/rad].
        damping: diagonal of K_d used this step [N m s/rad].
        feedforward: the seed's feedforward v (enters as ``−v``) [N m].
        cost: tracking cost J_e = ½ εᵀ M(q) ε [J].
        tau_model: the model term τ_model (zeros for ``"none"``) [N m].
        q_des: the filtered target that was tracked [rad].
        saturated: which joints were clipped at the effort limit (bool).
        tau_unsaturated: the torque before saturation [N m].
    """

    tau: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    feedforward: np.ndarray
    cost: float
    tau_model: np.ndarray
    q_des: np.ndarray
    saturated: np.ndarray
    tau_unsaturated: np.ndarray


def inertia_diagonal(hand: HandModel) -> np.ndarray:
    """Largest diagonal of M(q) over a fixed set of configurations (nv,) [kg m²].

    The set is the neutral pose, both joint-limit corners and their midpoint (finite limits
    only), so gains derived from it are sized for the heaviest pose each joint sees.
    Armature is included (it is part of Pinocchio's M).
    """
    lo, hi = hand.lower, hand.upper
    lo = np.where(np.isfinite(lo), lo, 0.0)
    hi = np.where(np.isfinite(hi), hi, 0.0)
    best = np.zeros(hand.nv)
    saved_q, saved_v = hand.q.copy(), hand.v.copy()
    for q in (hand.neutral(), lo, hi, 0.5 * (lo + hi)):
        hand.update(q)
        best = np.maximum(best, np.diag(hand.mass_matrix()))
    hand.update(saved_q, saved_v)
    return best


def pd_gains(
    m: np.ndarray, bandwidth_hz: float | np.ndarray, damping_ratio: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Per-joint PD gains for a decoupled second-order servo of inertia ``m``.

    ``ω = 2π·bandwidth``, ``K = m ω²`` [N m/rad], ``D = 2 ζ ω m`` [N m s/rad]: each joint
    alone behaves as ``m ë + D ė + K e = 0`` with natural frequency ω and damping ratio ζ.
    """
    w = 2.0 * math.pi * np.asarray(bandwidth_hz, dtype=float)
    return m * w * w, 2.0 * damping_ratio * w * m


class Controller(ABC):
    """Base class: state in, saturated torque out (see the module docstring for the pipeline).

    Args:
        hand: the :class:`HandModel` (Pinocchio) of the controlled hand. The controller
            calls ``hand.update(q, v)`` every step.
        tau_model: model term added to the command: ``"none"`` (0), ``"gravity"`` (g(q),
            Pinocchio), ``"reference_dynamics"`` (``M(q) q̈_r + C(q, q̇) q̇_r + g(q)`` with
            ``q̇_r = q̇_d − π e``, ``q̈_r = q̈_d − π ė``; Slotine–Li as in Yang et al. 2011).
        pi: sliding-error gain π in ``ε = ė + π e`` [1/s] (scalar or (nv,)); used for
            J_e and the reference dynamics (and the adaptation of the adaptive controller).
        effort_limit: torque saturation per joint [N m] (scalar or (nv,)); default the
            model's effort limits.
        max_target_velocity: rate limit of the filtered target [rad/s] (scalar or (nv,));
            default the model's velocity limits; ``inf`` disables it.
        clip_targets: clip targets to the model's joint limits (default True).
        stale_after: target watchdog timeout [s] (``None`` disables it).
    """

    name: ClassVar[str] = "controller"

    def __init__(
        self,
        hand: HandModel,
        *,
        tau_model: str = "gravity",
        pi: float | npt.ArrayLike = 10.0,
        effort_limit: float | npt.ArrayLike | None = None,
        max_target_velocity: float | npt.ArrayLike | None = None,
        clip_targets: bool = True,
        stale_after: float | None = 0.5,
    ):
        if not isinstance(hand, HandModel):
            raise InvalidParameterError(f"hand must be a HandModel, got {type(hand).__name__}")
        if tau_model not in TAU_MODELS:
            raise UnknownNameError("tau_model", tau_model, TAU_MODELS)
        self.hand = hand
        nv = self.nv = hand.nv
        self.tau_model = tau_model
        self.pi = per_joint(pi, nv, "pi")
        if not (self.pi > 0).all():
            raise InvalidParameterError(f"pi must be > 0 [1/s], got {self.pi.tolist()}")
        limit = hand.effort_limit if effort_limit is None else effort_limit
        self.effort_limit = per_joint(limit, nv, "effort_limit", allow_inf=True)
        if not (self.effort_limit > 0).all():
            bad = [hand.joint_names[i] for i in np.flatnonzero(~(self.effort_limit > 0))]
            raise InvalidParameterError(
                f"effort limits must be > 0 [N m]; joints {bad} have none: pass effort_limit="
            )
        vmax = hand.velocity_limit if max_target_velocity is None else max_target_velocity
        self.clip_targets = bool(clip_targets)
        self.target_filter = TargetFilter(
            nv,
            lower=hand.lower if clip_targets else None,
            upper=hand.upper if clip_targets else None,
            max_velocity=per_joint(vmax, nv, "max_target_velocity", allow_inf=True),
            stale_after=stale_after,
        )
        self._neg_limit = -self.effort_limit
        self._zeros = np.zeros(nv)
        self._zeros.setflags(write=False)
        self._started = False
        self.saturation_count = 0  # joint entries saturated since reset
        self.saturated_steps = 0  # steps with at least one saturated joint
        self.steps = 0

    # ------------------------------------------------------------------ interface
    def reset(self, q0: npt.ArrayLike | None = None) -> None:
        """Restart the controller at configuration ``q0`` [rad] (default the model's neutral).

        Resets the target filter (which then holds ``q0``), the saturation counters and the
        subclass state (phase and adaptation of the adaptive controller).
        """
        from compliant_hand.hand_model import check_vector

        q0 = self.hand.neutral() if q0 is None else check_vector(q0, self.nv, "q0")
        self.target_filter.reset(q0)
        self.saturation_count = 0
        self.saturated_steps = 0
        self.steps = 0
        self._reset()
        self._started = True

    def compute(
        self,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        q_des: npt.ArrayLike,
        dt: float,
        v_des: npt.ArrayLike | None = None,
        *,
        a_des: npt.ArrayLike | None = None,
        fresh: bool | None = None,
    ) -> ControlOutput:
        """One control step.

        Args:
            q: joint positions (nv,) [rad] (finite).
            v: joint velocities (nv,) [rad/s] (finite).
            q_des: target (nv,) [rad]; NaN/inf entries are rejected by the target filter.
            dt: time since the previous call [s] (> 0); integrates phase and adaptation.
            v_des: desired velocity q̇_d (nv,) [rad/s], default 0 (the seed's choice).
            a_des: desired acceleration q̈_d (nv,) [rad/s²] for ``"reference_dynamics"``,
                default 0.
            fresh: whether ``q_des`` is a new target for the staleness watchdog
                (default: it is when it differs from the previous one).

        Returns:
            :class:`ControlOutput` with a finite torque within the effort limits.

        Raises:
            InvalidStateError: non-finite or wrongly sized ``q``, ``v`` or ``q_des``.
            InvalidParameterError: ``dt`` not finite and > 0.
        """
        if not (0.0 < dt < math.inf):  # also rejects NaN
            raise InvalidParameterError(f"dt must be finite and > 0 [s], got {dt!r}")
        hand = self.hand
        hand.update(q, v)
        q = hand.q
        v = hand.v
        if not self._started:
            self.reset(q)
        flt = self.target_filter
        q_d = flt.filter(q_des, dt, fresh)
        e = q - q_d
        v_d = flt.filter_velocity(v_des)
        e_dot = v if v_d is None else v - v_d
        eps = e_dot + self.pi * e
        M = hand.mass_matrix(copy=False)
        cost = 0.5 * float(eps @ M @ eps)
        tm = self.tau_model
        if tm == "gravity":
            tau_m = hand.gravity()
        elif tm == "none":
            tau_m = self._zeros
        else:
            qr_dot = -self.pi * e if v_d is None else v_d - self.pi * e
            qr_ddot = -self.pi * e_dot
            if a_des is not None:
                qr_ddot = qr_ddot + self._check_a_des(a_des)
            tau_m = M @ qr_ddot + hand.coriolis(copy=False) @ qr_dot + hand.gravity(copy=False)
        K, D, ff = self._gains(e, e_dot, eps, dt, M)
        raw = tau_m - ff
        raw -= K * e
        raw -= D * e_dot
        # raw·0 is NaN iff an entry is non-finite; cannot happen with finite inputs, never emit it
        if not math.isfinite(raw.dot(self._zeros)):
            raise InvalidStateError(f"{self.name} controller produced a non-finite torque at q={q.tolist()}")
        tau = np.minimum(raw, self.effort_limit)
        np.maximum(tau, self._neg_limit, out=tau)
        sat = tau != raw
        self.steps += 1
        if sat.any():
            self.saturation_count += int(np.count_nonzero(sat))
            self.saturated_steps += 1
        return ControlOutput(tau, K, D, ff, cost, tau_m, q_d, sat, raw)

    def counters(self) -> dict[str, int]:
        """Target-filter counters plus ``saturated`` (joint entries) and ``saturated_steps``."""
        c = self.target_filter.counters()
        c["saturated"] = self.saturation_count
        c["saturated_steps"] = self.saturated_steps
        return c

    def params(self) -> dict:
        """JSON-serialisable parameters of this controller (for result files)."""
        p = {
            "controller": self.name,
            "tau_model": self.tau_model,
            "pi": self.pi.tolist(),
            "effort_limit": [float(x) if math.isfinite(x) else None for x in self.effort_limit],
            "clip_targets": self.clip_targets,
            "target_filter": self.target_filter.params(),
        }
        p.update(self._params())
        return p

    # ------------------------------------------------------------------ subclass hooks
    @abstractmethod
    def _gains(
        self, e: np.ndarray, e_dot: np.ndarray, eps: np.ndarray, dt: float, M: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Stiffness, damping (diagonals) and feedforward for this step, each (nv,)."""

    def _reset(self) -> None:  # noqa: B027 - optional hook
        """Reset subclass state (called by :meth:`reset`)."""

    @abstractmethod
    def _params(self) -> dict:
        """Subclass parameters for :meth:`params`."""

    def _check_a_des(self, a_des: npt.ArrayLike) -> np.ndarray:
        from compliant_hand.hand_model import check_vector

        return check_vector(a_des, self.nv, "a_des")

    def __repr__(self) -> str:
        return f"{type(self).__name__}(hand={self.hand.name!r}, tau_model={self.tau_model!r})"
