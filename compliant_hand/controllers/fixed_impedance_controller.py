"""Baseline (b) of the seed: impedance control with constant per-joint gains."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from compliant_hand.controllers.controller import Controller, inertia_diagonal, pd_gains, per_joint
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.hand_model import HandModel

#: Default closed-loop bandwidth of the impedance controllers [Hz] (ω = 2π·5 ≈ 31 rad/s).
DEFAULT_IMPEDANCE_BANDWIDTH_HZ = 5.0


def default_impedance_gains(
    hand: HandModel, bandwidth_hz: float = DEFAULT_IMPEDANCE_BANDWIDTH_HZ, damping_ratio: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Compliant default gains: ``K = m ω²``, ``D = 2 ζ ω m`` with m the largest M_ii.

    For the Shadow hand at 5 Hz a distal phalanx (m ≈ 2.0e-4 kg m², armature included)
    gets K ≈ 0.20 N m/rad and D ≈ 0.013 N m s/rad: ``D·dt/m ≈ 0.06`` and ``ω·dt ≈ 0.03``
    at 1 kHz, far inside the explicit-control stability region; a 1 rad error asks for
    0.2 N m, a tenth of the 2 N m effort limit (compliant by design).
    """
    return pd_gains(inertia_diagonal(hand), bandwidth_hz, damping_ratio)


class FixedImpedanceController(Controller):
    """Constant-gain impedance control, the seed's condition (b).

    ``τ = τ_model − K_s e − K_d ė``, ``e = q − q_d``, ``ė = q̇ − q̇_d``, saturated at the
    effort limits (the shared :class:`Controller` pipeline).

    Args:
        hand: the hand model.
        stiffness: K_s diagonal [N m/rad], scalar or (nv,); default
            :func:`default_impedance_gains` (5 Hz, critically damped, per joint from M(q)).
        damping: K_d diagonal [N m s/rad], scalar or (nv,); default as above.
        tau_model: ``"none"`` | ``"gravity"`` | ``"reference_dynamics"`` (default gravity).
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
        tau_model: str = "gravity",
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
        self._zero_ff = np.zeros(self.nv)
        for arr in (self.stiffness, self.damping, self._zero_ff):
            arr.setflags(write=False)  # shared with every ControlOutput

    def _gains(self, e, e_dot, eps, dt, M):
        return self.stiffness, self.damping, self._zero_ff

    def _params(self) -> dict:
        return {
            "bandwidth_hz": self.bandwidth_hz,
            "stiffness": self.stiffness.tolist(),
            "damping": self.damping.tolist(),
        }
