"""Model terms τ_model: the model-based part of every controller's torque.

Each controller forms ``τ = τ_model − K_s e − K_d ė − v`` (see
:mod:`compliant_hand.controllers.controller`). ``τ_model`` is a small callable object,
picked by name from :data:`MODEL_TERMS` or passed directly as ``tau_model=``::

    class ViscousFriction:
        name = "viscous"

        def __call__(self, hand, M, e, e_dot, v_des, a_des, pi):
            return hand.gravity() + hand.damping * hand.v      # [N m]

    register_model_term("viscous", ViscousFriction())
    ctrl = FixedImpedanceController(hand, tau_model="viscous")   # or tau_model=ViscousFriction()

Built-in terms: ``"none"`` (0, the seed), ``"gravity"`` (g(q)),
``"reference_dynamics"`` (Slotine–Li, ``M q̈_r + C(q, q̇) q̇_r + g``) and
``"joint_friction"`` (g(q) plus the modelled joint damping and friction along the desired
velocity).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from compliant_hand.exceptions import InvalidParameterError, UnknownNameError
from compliant_hand.hand_model import HandModel


@runtime_checkable
class ModelTerm(Protocol):
    """The model term τ_model [N m] of one control step.

    Called once per :meth:`Controller.compute` after ``hand`` was updated at the measured
    ``(q, v)`` (read them as ``hand.q`` [rad], ``hand.v`` [rad/s]). Arguments:

    * ``hand``: the :class:`HandModel`, up to date (``hand.gravity()``, ``hand.coriolis()``...).
    * ``M``: ``hand.mass_matrix(copy=False)``, M(q) (nv, nv) [kg m²]; read only.
    * ``e``: ``q − q_target`` (nv,) [rad]; ``e_dot``: ``q̇ − v_des`` (nv,) [rad/s].
    * ``v_des``: filtered desired velocity (nv,) [rad/s], or ``None`` meaning 0.
    * ``a_des``: validated desired acceleration (nv,) [rad/s²], or ``None`` meaning 0.
    * ``pi``: the sliding-error gain π (nv,) [1/s].

    Returns a finite (nv,) torque [N m]. The array is stored in
    :attr:`ControlOutput.tau_model` and not modified by the controller. A term must not
    modify its arguments, nor update ``hand``. An optional ``name`` attribute names the
    term in :meth:`Controller.params`.
    """

    def __call__(
        self,
        hand: HandModel,
        M: np.ndarray,
        e: np.ndarray,
        e_dot: np.ndarray,
        v_des: np.ndarray | None,
        a_des: np.ndarray | None,
        pi: np.ndarray,
    ) -> np.ndarray:
        """τ_model (nv,) [N m] for this step."""
        ...


class NoModel:
    """``τ_model = 0``: no model term (the seed's controller)."""

    name = "none"

    def __init__(self) -> None:
        self._zeros: dict[int, np.ndarray] = {}

    def __call__(self, hand, M, e, e_dot, v_des, a_des, pi) -> np.ndarray:
        """A shared read-only zero vector (nv,) [N m]."""
        nv = len(e)
        z = self._zeros.get(nv)
        if z is None:
            z = self._zeros[nv] = np.zeros(nv)
            z.setflags(write=False)
        return z


class Gravity:
    """``τ_model = g(q)`` [N m], Pinocchio's generalized gravity at the measured q."""

    name = "gravity"

    def __call__(self, hand, M, e, e_dot, v_des, a_des, pi) -> np.ndarray:
        """g(q) (nv,) [N m] (a copy)."""
        return hand.gravity()


class ReferenceDynamics:
    """Slotine–Li reference dynamics (Yang et al. 2011) [N m].

    ``τ_model = M(q) q̈_r + C(q, q̇) q̇_r + g(q)`` with the reference velocity
    ``q̇_r = v_des − π e`` [rad/s] and acceleration ``q̈_r = a_des − π ė`` [rad/s²].
    ``M q̈_r + C q̇_r`` comes from :meth:`HandModel.inertial_torque` (two RNEA passes, no
    Coriolis matrix; equal to the matrix products to round-off).
    """

    name = "reference_dynamics"

    def __call__(self, hand, M, e, e_dot, v_des, a_des, pi) -> np.ndarray:
        """``M q̈_r + C q̇_r + g`` (nv,) [N m] (a new array)."""
        qr_dot = -pi * e if v_des is None else v_des - pi * e
        qr_ddot = -pi * e_dot if a_des is None else a_des - pi * e_dot  # a − πė ≡ a + (−π)ė
        # e, ė, π, a_des are validated finite (nv,) float64 arrays: the trusted entry.
        tau = hand._inertial_torque(qr_ddot, qr_dot)
        tau += hand.gravity(copy=False)
        return tau


class JointFriction:
    """Gravity plus the modelled joint damping and friction along the desired velocity [N m].

    ``τ_model = g(q) + b ⊙ v_des + f ⊙ tanh(v_des / v_s)`` with b = ``hand.damping``,
    f = ``hand.friction`` (MuJoCo's ``frictionloss``) and ``v_s`` = :attr:`smoothing`
    [rad/s]. It is a feedforward on the *desired* motion: it adds no feedback (so it does
    not move the explicit-loop stability bound) and is g(q) alone when no ``v_des`` is given.
    """

    name = "joint_friction"
    smoothing = 0.01  # [rad/s]

    def __call__(self, hand, M, e, e_dot, v_des, a_des, pi) -> np.ndarray:
        """``g + b v_des + f tanh(v_des/v_s)`` (nv,) [N m]."""
        g = hand.gravity()
        if v_des is None:
            return g
        return g + hand.model.damping * v_des + hand.model.friction * np.tanh(v_des / self.smoothing)


#: Term types whose output needs no shape check (they return (nv,) by construction).
BUILTIN_TERM_TYPES = (NoModel, Gravity, ReferenceDynamics, JointFriction)

#: name → model term (the objects ``tau_model="name"`` selects).
MODEL_TERMS: dict[str, ModelTerm] = {
    "none": NoModel(),
    "gravity": Gravity(),
    "reference_dynamics": ReferenceDynamics(),
    "joint_friction": JointFriction(),
}


def register_model_term(name: str, term: ModelTerm, *, replace: bool = False) -> None:
    """Make ``term`` selectable as ``tau_model=name`` (see :class:`ModelTerm`).

    Raises:
        InvalidParameterError: ``name`` is not a non-empty string, ``term`` is not callable,
            or ``name`` is already registered and ``replace`` is False.
    """
    if not isinstance(name, str) or not name:
        raise InvalidParameterError(f"a model term name must be a non-empty string, got {name!r}")
    if not callable(term):
        raise InvalidParameterError(f"model term {name!r} must be callable, got {type(term).__name__}")
    if name in MODEL_TERMS and not replace:
        raise InvalidParameterError(f"model term {name!r} is already registered; pass replace=True")
    MODEL_TERMS[name] = term


def resolve_model_term(tau_model: str | ModelTerm) -> tuple[str, ModelTerm]:
    """``(name, term)`` for a registered name or a term object.

    A term object is named by its ``name`` attribute, else by its registered name, else
    by its class name.

    Raises:
        UnknownNameError: ``tau_model`` is neither a registered name nor callable.
    """
    if isinstance(tau_model, str):
        term = MODEL_TERMS.get(tau_model)
        if term is None:
            raise UnknownNameError("tau_model", tau_model, list(MODEL_TERMS))
        return tau_model, term
    if not callable(tau_model):
        raise UnknownNameError("tau_model", str(tau_model), list(MODEL_TERMS))
    name = getattr(tau_model, "name", None)
    if not isinstance(name, str):
        registered = [k for k, t in MODEL_TERMS.items() if t is tau_model]
        name = registered[0] if registered else type(tau_model).__name__
    return name, tau_model
