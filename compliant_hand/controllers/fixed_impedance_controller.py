"""Baseline (b) of the seed: impedance control with constant per-joint gains."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from compliant_hand.controllers.controller import Controller, Gains, inertia_diagonal, pd_gains, per_joint
from compliant_hand.controllers.model_terms import ModelTerm
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.hand_model import HandModel

#: Default closed-loop bandwidth of the impedance controllers [Hz] (ω = 2π·5 ≈ 31 rad/s).
DEFAULT_IMPEDANCE_BANDWIDTH_HZ = 5.0


def default_impedance_gains(
    hand: HandModel, bandwidth_hz: float = DEFAULT_IMPEDANCE_BANDWIDTH_HZ, damping_ratio: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Compliant default gains (K [N m/rad], D [N m s/rad]), each (nv,).

    ``K = m ω²``, ``D = 2 ζ ω m`` with ``ω = 2π·bandwidth_hz`` [rad/s] and m the largest
    M_ii per joint [kg m²] (:func:`~compliant_hand.controllers.controller.inertia_diagonal`,
    armature included). An explicit loop of period dt is stable for ``ω·dt`` and ``D·dt/m``
    well below 2; the values for the Shadow hand are in docs/controllers.md.
    """
    return pd_gains(inertia_diagonal(hand), bandwidth_hz, damping_ratio)


class FixedImpedanceController(Controller):
    """Constant-gain impedance control, the seed's condition (b).

    ``τ = τ_model − K_s e − K_d ė``, ``e = q − q_target``, ``ė = q̇ − v_des``, saturated at
    the effort limits (the shared :class:`Controller` pipeline).

    Args:
        hand: the hand model.
        stiffness: K_s diagonal [N m/rad], scalar or (nv,); default
            :func:`default_impedance_gains` at ``bandwidth_hz`` (critically damped).
        damping: K_d diagonal [N m s/rad], scalar or (nv,); default as above.
        bandwidth_hz: bandwidth of the default gains [Hz] (default 5).
        tau_model: a model-term name or object (default ``"gravity"``; see :class:`Controller`).
        **kwargs: the shared options of :class:`Controller` (``pi`` [1/s],
            ``effort_limit`` [N m], ``max_target_velocity`` [rad/s], ``clip_targets``,
            ``stale_after`` [s]).
    """

    name = "fixed"

    def __init__(
        self,
        hand: HandModel,
        *,
        stiffness: float | npt.ArrayLike | None = None,
        damping: float | npt.ArrayLike | None = None,
        bandwidth_hz: float = DEFAULT_IMPEDANCE_BANDWIDTH_HZ,
        tau_model: str | ModelTerm = "gravity",
        **kwargs,
    ):
        super().__init__(hand, tau_model=tau_model, **kwargs)
        if not bandwidth_hz > 0:
            raise InvalidParameterError(f"bandwidth_hz must be > 0 Hz, got {bandwidth_hz!r}")
        self.bandwidth_hz = float(bandwidth_hz)
        if stiffness is None or damping is None:
            k0, d0 = default_impedance_gains(hand, self.bandwidth_hz)
        self.stiffness = per_joint(k0 if stiffness is None else stiffness, self.nv, "stiffness")
        self.damping = per_joint(d0 if damping is None else damping, self.nv, "damping")
        zero_ff = np.zeros(self.nv)
        for arr in (self.stiffness, self.damping, zero_ff):
            arr.setflags(write=False)  # shared with every ControlOutput
        self._constant_gains = Gains(self.stiffness, self.damping, zero_ff)

    def gains(self) -> Gains:
        """The constant gains (K_s [N m/rad], K_d [N m s/rad], v = 0 [N m]), read-only arrays."""
        return self._constant_gains

    def _params(self) -> dict:
        return {
            "bandwidth_hz": self.bandwidth_hz,
            "stiffness": self.stiffness.tolist(),
            "damping": self.damping.tolist(),
        }
