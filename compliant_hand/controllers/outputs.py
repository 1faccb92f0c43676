"""The records a control step returns: :class:`ControlOutput` and :class:`Gains`."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt


class ControlOutput(NamedTuple):
    """Result of one :meth:`Controller.compute` call (arrays are (nv,), Pinocchio order).

    Arrays are owned by the caller, except that constant gains of the baselines and the
    zero model term of ``"none"`` are shared read-only arrays.

    Attributes:
        tau: joint torque to apply, saturated at the effort limits [N m].
        stiffness: diagonal of K_s used this step [N m/rad].
        damping: diagonal of K_d used this step [N m s/rad].
        feedforward: the seed's feedforward v (enters as ``−v``) [N m].
        cost: tracking cost J_e = ½ εᵀ M(q) ε [J].
        tau_model: the model term τ_model (zeros for ``"none"``) [N m].
        q_des: the filtered target ``q_target`` that was tracked [rad].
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


class Gains(NamedTuple):
    """The current gains of a controller, as returned by :meth:`Controller.gains` ((nv,) each).

    Attributes:
        stiffness: diagonal of K_s [N m/rad].
        damping: diagonal of K_d [N m s/rad].
        feedforward: v, entering the torque as ``−v`` [N m].
    """

    stiffness: np.ndarray
    damping: np.ndarray
    feedforward: np.ndarray


def holds(held: np.ndarray, given: npt.ArrayLike) -> bool:
    """Whether ``given`` is ``held`` or has the same shape and values (cheap)."""
    if given is held:
        return True
    if type(given) is not np.ndarray:
        try:
            given = np.asarray(given, dtype=np.float64)
        except (TypeError, ValueError):
            return False
    return given.shape == held.shape and bool((given == held).all())
