"""The controller interface shared by the adaptive controller and both baselines.

Every controller maps a joint state and a joint target to a torque through the same
pipeline, implemented once here (:meth:`Controller.compute`) so that the comparison
between controllers is fair:

1. ``dt`` and the state are validated (a non-finite ``q`` or ``v`` raises
   :class:`~compliant_hand.exceptions.InvalidStateError`; no torque is produced), and the
   hand model is updated at ``(q, v)`` (unless the caller already did, ``model_updated``).
   The :class:`~compliant_hand.controllers.watchdog.SensorWatchdog` checks the reading
   (frozen under torque, jumps faster than the velocity limit).
2. :class:`~compliant_hand.controllers.safety.TargetFilter` turns the raw ``q_des``
   (possibly NaN, out of limits, jumping) into a safe target ``q_target``.
3. ``e = q − q_target``, ``ė = q̇ − v_des`` (``v_des = 0`` unless given), ``ε = ė + π e``.
4. The model term ``τ_model`` (:mod:`~compliant_hand.controllers.model_terms`).
5. :meth:`Controller.advance` steps the controller's state (phase, adaptation), then
   :meth:`Controller.gains` reads the per-joint stiffness ``K_s``, damping ``K_d`` and
   feedforward ``v``; ``τ = τ_model − K_s e − K_d ė − v``.
   A joint the watchdog flags keeps its adaptation frozen and its gains ramp to a floor.
6. ``τ`` is saturated at the effort limits (saturations are counted).

Default gains come from the whole joint model (inertia, damping, friction, effort limit,
control period): :mod:`~compliant_hand.controllers.gains`.

The tracking cost ``J_e = ½ εᵀ M(q) ε`` [J] is computed and returned every step.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from compliant_hand.controllers import layout as L
from compliant_hand.controllers.compiled import CompiledStep
from compliant_hand.controllers.gains import (
    DEFAULT_CONTROL_DT,
    DefaultGains,
    JointModel,
    default_gains,
    inertia_diagonal,
    joint_model,
    warn_limited,
)
from compliant_hand.controllers.model_terms import (
    BUILTIN_TERM_TYPES,
    MODEL_TERMS,
    Gravity,
    ModelTerm,
    NoModel,
    resolve_model_term,
)
from compliant_hand.controllers.outputs import ControlOutput, Gains, holds
from compliant_hand.controllers.safety import TargetFilter, per_joint
from compliant_hand.controllers.watchdog import SensorWatchdog
from compliant_hand.exceptions import InvalidParameterError, InvalidStateError
from compliant_hand.hand_model import HandModel, check_vector
from compliant_hand.hand_model.jit import load_kernels

__all__ = [
    "DEFAULT_CONTROL_DT",
    "TAU_MODELS",
    "ControlOutput",
    "Controller",
    "Gains",
    "inertia_diagonal",
    "pd_gains",
]

#: The registered model-term names (a live view of :data:`MODEL_TERMS`' keys).
TAU_MODELS = MODEL_TERMS.keys()

_ND, _F64, _INF = np.ndarray, np.dtype(np.float64), math.inf
_new_output = tuple.__new__  # a ControlOutput without NamedTuple.__new__'s extra call (hot path)


def pd_gains(
    m: np.ndarray, bandwidth_hz: float | np.ndarray, damping_ratio: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Per-joint PD gains for a decoupled second-order servo of inertia ``m`` [kg m²].

    ``ω = 2π·bandwidth`` [rad/s], ``K = m ω²`` [N m/rad], ``D = 2 ζ ω m`` [N m s/rad]: each
    joint alone behaves as ``m ë + D ė + K e = 0`` with natural frequency ω and damping
    ratio ζ.
    """
    w = 2.0 * math.pi * np.asarray(bandwidth_hz, dtype=float)
    return m * w * w, 2.0 * damping_ratio * w * m


class Controller(CompiledStep, ABC):
    """Base class: state in, saturated torque out (see the module docstring for the pipeline).

    **Writing a controller.** Subclass, give it a ``name`` and implement two public hooks:

    * :meth:`gains` → :class:`Gains` ``(K_s, K_d, v)``: a *pure read* of the current gains,
      callable any number of times without changing anything;
    * :meth:`advance` ``(e, e_dot, eps, dt, M)``: the explicit state step, called once per
      :meth:`compute` before :meth:`gains` (default: nothing, for constant gains).

    Optionally override ``_reset()`` (clear the state; called by :meth:`reset`) and
    ``_params()`` (extra entries of :meth:`params`). For example, impedance with an
    integral term in the feedforward, ``v = ∫ k_i e dt``::

        class IntegralImpedance(Controller):
            name = "integral"

            def __init__(self, hand, *, stiffness=1.0, damping=0.05, k_i=0.5, **kwargs):
                super().__init__(hand, **kwargs)
                self.k = per_joint(stiffness, self.nv, "stiffness")   # [N m/rad]
                self.d = per_joint(damping, self.nv, "damping")       # [N m s/rad]
                self.k_i = float(k_i)                                 # [N m/(rad s)]
                self._reset()

            def _reset(self):
                self.integral = np.zeros(self.nv)                     # [N m]

            def advance(self, e, e_dot, eps, dt, M):
                self.integral += self.k_i * e * dt

            def gains(self):
                return Gains(self.k, self.d, self.integral.copy())

    Args:
        hand: the :class:`HandModel` (Pinocchio) of the controlled hand. The controller
            calls ``hand.update(q, v)`` every step (see :meth:`compute`).
        tau_model: the model term τ_model [N m]: a name registered in
            :data:`~compliant_hand.controllers.model_terms.MODEL_TERMS` (``"none"``,
            ``"gravity"``, ``"reference_dynamics"``, or one added with
            :func:`~compliant_hand.controllers.model_terms.register_model_term`) or a
            :class:`~compliant_hand.controllers.model_terms.ModelTerm` object.
        pi: sliding-error gain π in ``ε = ė + π e`` [1/s] (scalar or (nv,)); used for
            J_e and the reference dynamics (and the adaptation of the adaptive controller).
        effort_limit: torque saturation per joint [N m] (scalar or (nv,)); default the
            model's effort limits.
        max_target_velocity: rate limit of the filtered target [rad/s] (scalar or (nv,));
            default the model's velocity limits; ``inf`` disables it.
        clip_targets: clip targets to the model's joint limits (default True).
        stale_after: target watchdog timeout [s] (``None`` disables it).
        sensor_watchdog: the :class:`~compliant_hand.controllers.watchdog.SensorWatchdog`
            on the measured positions: ``True`` (default settings), ``False``/``None`` (off),
            or a dict of its keyword options (``frozen_time``, ``frozen_torque``,
            ``noise_floor``, ``jump_margin``, ``hold_time``, ``ramp_time``, ``gain_floor``).

    Raises:
        UnknownNameError: ``tau_model`` is not a registered name nor a term object.
        InvalidParameterError: a parameter out of range.
    """

    name: ClassVar[str] = "controller"

    def __init__(
        self,
        hand: HandModel,
        *,
        tau_model: str | ModelTerm = "gravity",
        pi: float | npt.ArrayLike = 10.0,
        effort_limit: float | npt.ArrayLike | None = None,
        max_target_velocity: float | npt.ArrayLike | None = None,
        clip_targets: bool = True,
        stale_after: float | None = 0.5,
        sensor_watchdog: bool | dict | None = True,
    ):
        if not isinstance(hand, HandModel):
            raise InvalidParameterError(f"hand must be a HandModel, got {type(hand).__name__}")
        self.tau_model, self.model_term = resolve_model_term(tau_model)
        self._check_term = type(self.model_term) not in BUILTIN_TERM_TYPES
        self.hand = hand
        nv = self.nv = hand.nv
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
        self.watchdog: SensorWatchdog | None = None
        if sensor_watchdog:
            options = sensor_watchdog if isinstance(sensor_watchdog, dict) else {}
            try:
                self.watchdog = SensorWatchdog(
                    nv, effort_limit=self.effort_limit, velocity_limit=hand.velocity_limit, **options
                )
            except TypeError as exc:
                raise InvalidParameterError(f"sensor_watchdog: {exc}") from None
        self._pack()
        self._zeros = np.zeros(nv)
        self._zeros.setflags(write=False)
        self._shape, self._out_shape = (nv,), (L.OUT_ROWS, nv)
        self._started, self._ready = False, None  # _ready: the compiled whole step, once reset
        self._kernels = load_kernels("compliant_hand.controllers.kernels")
        self._fast = None  # a subclass's compiled law (advance, gains, torque), when kernels run
        self._fused = None  # a subclass's compiled whole step (built-in gravity or no model term)
        term = type(self.model_term)
        self._gravity_term = term is Gravity
        if term is NoModel:
            self._none = self.model_term(hand, None, self._zeros, None, None, None, self.pi)  # type: ignore[arg-type]
        self._builtin_term = term is Gravity or term is NoModel

    @property
    def saturation_count(self) -> int:
        """Joint entries saturated since the reset."""
        return int(self._cst[L.CS_SAT])

    @property
    def saturated_steps(self) -> int:
        """Steps with at least one saturated joint since the reset."""
        return int(self._cst[L.CS_SAT_STEPS])

    @property
    def steps(self) -> int:
        """Steps that produced a torque since the reset."""
        return int(self._cst[L.CS_STEPS])

    # ------------------------------------------------------------------ interface
    def reset(self, q0: npt.ArrayLike | None = None) -> None:
        """Restart the controller at configuration ``q0`` [rad] (default the model's neutral).

        Resets the target filter (which then holds ``q0``), the saturation counters and the
        subclass state (phase and adaptation of the adaptive controller).
        """
        q0 = self.hand.neutral() if q0 is None else check_vector(q0, self.nv, "q0")
        self.target_filter.reset(q0)
        self._cst[:] = 0
        if self.watchdog is not None:
            self.watchdog.reset()
        self._reset()
        self._started, self._ready = True, self._fused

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
        model_updated: bool = False,
    ) -> ControlOutput:
        """One control step (the pipeline of the module docstring).

        By default ``compute`` calls ``hand.update(q, v)`` itself, so any number of
        controllers (or other code) may share one :class:`HandModel`: each step recomputes
        the dynamics at its own state. A loop that has just called ``hand.update(q, v)``
        for its own use may pass ``model_updated=True`` to skip the second update (CRBA and
        gravity); ``compute`` then uses ``hand.q``/``hand.v`` and first checks that ``q``
        and ``v`` are those arrays or equal to them, so a hand updated elsewhere in between
        (e.g. by another controller sharing it) raises instead of being used silently.

        Args:
            q: joint positions (nv,) [rad] (finite).
            v: joint velocities (nv,) [rad/s] (finite).
            q_des: target (nv,) [rad]; NaN/inf entries are rejected by the target filter.
            dt: time since the previous call [s] (> 0); integrates phase and adaptation.
            v_des: desired velocity (nv,) [rad/s], default 0 (the seed's choice).
            a_des: desired acceleration (nv,) [rad/s²] for the model term (used by
                ``"reference_dynamics"``), default 0.
            fresh: whether ``q_des`` is a new target for the staleness watchdog
                (default: it is when it differs from the previous one).
            model_updated: the caller has already called ``hand.update(q, v)`` with these
                ``q`` and ``v`` (default False: ``compute`` updates the hand).

        Returns:
            :class:`ControlOutput` with a finite torque within the effort limits.

        Raises:
            InvalidStateError: non-finite or wrongly sized ``q``, ``v``, ``q_des`` or
                ``a_des``; with ``model_updated``, a hand that does not hold ``(q, v)``.
            InvalidParameterError: ``dt`` not finite and > 0.
        """
        if not (0.0 < dt < _INF):  # also rejects NaN
            raise InvalidParameterError(f"dt must be finite and > 0 [s], got {dt!r}")
        hand = self.hand
        if model_updated:
            if not (holds(hand.q, q) and holds(hand.v, v)):
                raise InvalidStateError(
                    "compute(model_updated=True): the hand model does not hold this q and v; "
                    "call hand.update(q, v) first, or leave model_updated=False"
                )
        else:
            hand.update(q, v)
        M = hand.mass_matrix(copy=False)  # raises if the model changed since the update
        if a_des is not None:
            a_des = check_vector(a_des, self.nv, "a_des")
        if not self._started:
            self.reset(hand.q)
        fused = self._ready  # everything in one compiled call (the hot path)
        if fused is not None and v_des is None and (a_des is None or self._builtin_term):
            if type(q_des) is not _ND or q_des.dtype is not _F64 or q_des.shape != self._shape:
                q_des = self.target_filter._numeric(q_des, "q_des")
            return fused(q_des, dt, -1 if fresh is None else 1 if fresh else 0, hand.q, hand.v, M)
        q, v = hand.q, hand.v  # the validated, read-only copies
        flt = self.target_filter
        kern = self._kernels
        if kern is None:
            q_target = flt.filter(q_des, dt, fresh)
            e = q - q_target
            v_d = None if v_des is None else flt.filter_velocity(v_des)
            e_dot = v if v_d is None else v - v_d
            eps = e_dot + self.pi * e
            cost = 0.5 * float(eps @ M @ eps)
        else:  # the same numbers, compiled (layout: the packed state, the output rows)
            raw = flt._numeric(q_des, "q_des")
            v_d = None if v_des is None else flt.filter_velocity(v_des)
            e_dot = v if v_d is None else v - v_d
            code = -1 if fresh is None else int(bool(fresh))
            if self._fused is not None and self._builtin_term:  # everything in one call (v_des given)
                return self._fused(raw, dt, code, q, e_dot, M)
            out = np.empty((L.OUT_ROWS, self.nv))
            cost = kern.control_errors(raw, dt, code, flt._buf, flt._fs, flt._st, q, e_dot, self.pi, M, out)
            q_target, e, eps = out[L.O_TARGET], out[L.O_E], out[L.O_EPS]
        wd = self.watchdog
        if wd is not None:
            wd.check(q, dt, self._last_tau if self._cst[L.CS_HAVE_TAU] else None)
        tau_m = self.model_term(hand, M, e, e_dot, v_d, a_des, self.pi)
        if self._check_term and (type(tau_m) is not np.ndarray or tau_m.shape != self._shape):
            raise InvalidStateError(
                f"model term {self.tau_model!r} must return an array of shape {self._shape}, "
                f"got {type(tau_m).__name__} {getattr(tau_m, 'shape', '')}"
            )
        if self._fast is not None:
            sat = np.empty(self.nv, dtype=bool)
            gains = self._fast(tau_m, e, e_dot, eps, dt, M, out, sat)
            if gains is None:
                self._nonfinite(q)
            tau, raw = out[L.O_TAU], out[L.O_RAW]
            K, D, ff = gains
        else:
            self.advance(e, e_dot, eps, dt, M)
            K, D, ff = self.gains()
            if wd is not None and wd.active:  # flagged joints: gains ramp to the watchdog's floor
                scale = wd.scale
                K, D, ff = K * scale, D * scale, ff * scale
            tau, sat, raw = self._torque_numpy(q, tau_m, K, D, ff, e, e_dot)
        return _new_output(ControlOutput, (tau, K, D, ff, cost, tau_m, q_target, sat, raw))

    def _torque_numpy(self, q, tau_m, K, D, ff, e, e_dot):
        """``τ = τ_model − v − K_s e − K_d ė`` saturated at the effort limits (the reference)."""
        raw = tau_m - ff
        raw -= K * e
        raw -= D * e_dot
        # raw·0 is NaN iff an entry is non-finite; cannot happen with finite inputs, never emit it
        if not math.isfinite(raw.dot(self._zeros)):
            self._nonfinite(q)
        tau = np.minimum(raw, self.effort_limit)
        np.maximum(tau, self._neg_limit, out=tau)
        sat = tau != raw
        self._last_tau[:] = tau
        cst = self._cst
        cst[L.CS_HAVE_TAU] = 1
        cst[L.CS_STEPS] += 1
        if sat.any():
            cst[L.CS_SAT] += int(np.count_nonzero(sat))
            cst[L.CS_SAT_STEPS] += 1
        return tau, sat, raw

    def _nonfinite(self, q: np.ndarray) -> None:
        raise InvalidStateError(f"{self.name} controller produced a non-finite torque at q={q.tolist()}")

    def counters(self) -> dict[str, int]:
        """Target-filter counters, ``saturated`` (entries), ``saturated_steps``, the watchdog's.

        The sensor watchdog adds ``sensor_frozen``, ``sensor_jumps`` (events) and
        ``sensor_flagged_steps`` (joint-steps).
        """
        c = self.target_filter.counters()
        c["saturated"] = self.saturation_count
        c["saturated_steps"] = self.saturated_steps
        if self.watchdog is not None:
            c.update(self.watchdog.counters())
        return c

    def joint_model(self, control_dt: float = DEFAULT_CONTROL_DT) -> JointModel:
        """The :class:`~compliant_hand.controllers.gains.JointModel` the default gains are sized from."""
        return joint_model(self.hand, control_dt, self.effort_limit)

    def _default_gains(
        self, bandwidth_hz, damping_ratio: float, control_dt: float, bounds=None
    ) -> DefaultGains:
        """The rule's defaults for this controller (warns, naming joints, where a bound wins)."""
        jm = self.joint_model(control_dt)
        gains = default_gains(
            jm, bandwidth_hz, damping_ratio, gravity_compensated=self.tau_model != "none", bounds=bounds
        )
        warn_limited(gains, f"{self.name} controller on {self.hand.name}", control_dt, stacklevel=4)
        return gains

    def params(self) -> dict:
        """JSON-serialisable parameters of this controller (for result files)."""
        p = {
            "controller": self.name,
            "tau_model": self.tau_model,
            "pi": self.pi.tolist(),
            "effort_limit": [float(x) if math.isfinite(x) else None for x in self.effort_limit],
            "clip_targets": self.clip_targets,
            "target_filter": self.target_filter.params(),
            "sensor_watchdog": None if self.watchdog is None else self.watchdog.params(),
        }
        p.update(self._params())
        return p

    # ------------------------------------------------------------------ subclass hooks
    def advance(  # noqa: B027 - optional hook, no-op for constant gains
        self, e: np.ndarray, e_dot: np.ndarray, eps: np.ndarray, dt: float, M: np.ndarray
    ) -> None:
        """Step the controller's state by ``dt`` [s] (phase, adaptation, ramps); default none.

        Called once per :meth:`compute`, after the target filter and before :meth:`gains`.

        Args:
            e: ``q − q_target`` (nv,) [rad].
            e_dot: ``q̇ − v_des`` (nv,) [rad/s].
            eps: sliding error ``ε = ė + π e`` (nv,) [rad/s].
            dt: time step [s] (> 0).
            M: M(q) at the measured state (nv, nv) [kg m²]; read only.
        """

    @abstractmethod
    def gains(self) -> Gains:
        """The current gains ``(K_s [N m/rad], K_d [N m s/rad], v [N m])``, each (nv,).

        A pure read: calling it changes nothing. The arrays may be shared read-only arrays
        (constant gains); do not modify them.
        """

    def _reset(self) -> None:  # noqa: B027 - optional hook
        """Reset subclass state (called by :meth:`reset`)."""

    def _params(self) -> dict:
        """Subclass parameters for :meth:`params` (default none)."""
        return {}

    def __repr__(self) -> str:
        return f"{type(self).__name__}(hand={self.hand.name!r}, tau_model={self.tau_model!r})"
