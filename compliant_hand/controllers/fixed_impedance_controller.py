"""Baseline (b) of the seed: impedance control with constant per-joint gains."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from compliant_hand.controllers.controller import Controller, Gains, per_joint
from compliant_hand.controllers.gains import DEFAULT_CONTROL_DT, default_gains, joint_model
from compliant_hand.controllers.model_terms import ModelTerm
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.hand_model import HandModel

#: Default closed-loop bandwidth of the impedance controllers [Hz] (ω = 2π·5 ≈ 31 rad/s).
DEFAULT_IMPEDANCE_BANDWIDTH_HZ = 5.0


def default_impedance_gains(
    hand: HandModel,
    bandwidth_hz: float = DEFAULT_IMPEDANCE_BANDWIDTH_HZ,
    damping_ratio: float = 1.0,
    *,
    control_dt: float = DEFAULT_CONTROL_DT,
    gravity_compensated: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Compliant default gains (K [N m/rad], D [N m s/rad]), each (nv,), from the whole joint model.

    The rule of :mod:`~compliant_hand.controllers.gains`: the closed loop
    ``m s² + (b + K_d) s + K_s`` of each joint (m its largest M_ii with armature, b the
    plant's damping) gets bandwidth ``bandwidth_hz`` and damping ratio ``damping_ratio``,
    the stiffness holds the friction loss within 0.01 rad, and both stay inside the
    explicit-loop stability bound at ``control_dt`` and the effort bound. (Without any
    damping, friction or binding bound this is ``K = m ω²``, ``D = 2 ζ ω m``.)
    """
    gains = default_gains(
        joint_model(hand, control_dt), bandwidth_hz, damping_ratio, gravity_compensated=gravity_compensated
    )
    return gains.stiffness, gains.damping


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
        control_dt: the control period the default gains are sized for [s] (default 1 ms).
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
        control_dt: float = DEFAULT_CONTROL_DT,
        tau_model: str | ModelTerm = "gravity",
        **kwargs,
    ):
        super().__init__(hand, tau_model=tau_model, **kwargs)
        if not bandwidth_hz > 0:
            raise InvalidParameterError(f"bandwidth_hz must be > 0 Hz, got {bandwidth_hz!r}")
        self.bandwidth_hz = float(bandwidth_hz)
        if not (0.0 < control_dt < np.inf):
            raise InvalidParameterError(f"control_dt must be > 0 [s], got {control_dt!r}")
        self.control_dt = float(control_dt)
        if stiffness is None or damping is None:
            defaults = self._default_gains(self.bandwidth_hz, 1.0, self.control_dt)
            k0, d0 = defaults.stiffness, defaults.damping
        self.stiffness = per_joint(k0 if stiffness is None else stiffness, self.nv, "stiffness")
        self.damping = per_joint(d0 if damping is None else damping, self.nv, "damping")
        zero_ff = np.zeros(self.nv)
        for arr in (self.stiffness, self.damping, zero_ff):
            arr.setflags(write=False)  # shared with every ControlOutput
        self._constant_gains = Gains(self.stiffness, self.damping, zero_ff)
        self._enable_constant_fast(FixedImpedanceController)

    def gains(self) -> Gains:
        """The constant gains (K_s [N m/rad], K_d [N m s/rad], v = 0 [N m]), read-only arrays."""
        return self._constant_gains

    def _params(self) -> dict:
        return {
            "bandwidth_hz": self.bandwidth_hz,
            "control_dt": self.control_dt,
            "stiffness": self.stiffness.tolist(),
            "damping": self.damping.tolist(),
        }
