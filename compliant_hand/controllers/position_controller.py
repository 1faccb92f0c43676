"""Baseline (c) of the seed: a stiff joint position servo ("position mode")."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from compliant_hand.controllers.controller import DEFAULT_CONTROL_DT, Controller, Gains, per_joint
from compliant_hand.controllers.model_terms import ModelTerm
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.hand_model import HandModel

#: Default servo bandwidth [Hz] (ω = 2π·20 rad/s).
DEFAULT_POSITION_BANDWIDTH_HZ = 20.0


class PositionController(Controller):
    """High-gain PD at the torque level, standing in for the seed's position mode.

    ``τ = τ_model − K_p e − K_v ė`` with the default gains of the joint model
    (:mod:`~compliant_hand.controllers.gains`) at ``ω = 2π·bandwidth_hz``: ``K_p = m ω²``,
    ``K_v = 2 ζ ω m`` for a joint with no damping, friction or binding bound (m its largest
    M_ii), the plant's damping counted towards the bandwidth, and, since the servo has no
    gravity term by default, a stiffness that holds the joint's largest gravity torque (and
    friction loss) within 0.01 rad.

    The torque passes through the same target filter and effort saturation as the two
    impedance controllers (one actuator model for all three), and the same object can
    drive a real torque-controlled hand. A real servo has no model, so ``tau_model``
    defaults to ``"none"``. Construction refuses ``ω·control_dt > 0.5`` for the default
    gains. Why 20 Hz, with the Shadow hand's numbers: docs/controllers.md.

    Args:
        hand: the hand model.
        bandwidth_hz: servo bandwidth [Hz] (scalar or (nv,)), used when ``kp``/``kv`` are
            not given.
        damping_ratio: ζ (dimensionless), default 1 (critically damped).
        kp: explicit stiffness [N m/rad] (scalar or (nv,)).
        kv: explicit damping [N m s/rad] (scalar or (nv,)).
        control_dt: the control period the gains are checked against [s] (default 1 ms);
            raises if ``ω·dt > 0.5`` (unstable or nearly so).
        tau_model: a model-term name or object (default ``"none"``; see :class:`Controller`).
        **kwargs: the shared :class:`Controller` options.
    """

    name = "position"

    def __init__(
        self,
        hand: HandModel,
        *,
        bandwidth_hz: float | npt.ArrayLike = DEFAULT_POSITION_BANDWIDTH_HZ,
        damping_ratio: float = 1.0,
        kp: float | npt.ArrayLike | None = None,
        kv: float | npt.ArrayLike | None = None,
        control_dt: float = DEFAULT_CONTROL_DT,
        tau_model: str | ModelTerm = "none",
        **kwargs,
    ):
        super().__init__(hand, tau_model=tau_model, **kwargs)
        bw = per_joint(bandwidth_hz, self.nv, "bandwidth_hz")
        if not (bw > 0).all():
            raise InvalidParameterError(f"bandwidth_hz must be > 0, got {bw.tolist()}")
        if not damping_ratio > 0:
            raise InvalidParameterError(f"damping_ratio must be > 0, got {damping_ratio!r}")
        if kp is None and 2 * np.pi * bw.max() * control_dt > 0.5:
            raise InvalidParameterError(
                f"bandwidth_hz={bw.max():g} is too high for control_dt={control_dt:g} s "
                f"(need 2*pi*bandwidth*dt <= 0.5, i.e. <= {0.5 / (2 * np.pi * control_dt):.0f} Hz)"
            )
        self.bandwidth_hz = bw
        self.damping_ratio = float(damping_ratio)
        self.control_dt = float(control_dt)
        if kp is None or kv is None:
            defaults = self._default_gains(bw, self.damping_ratio, self.control_dt)
            k, d = defaults.stiffness, defaults.damping
        self.kp = per_joint(k if kp is None else kp, self.nv, "kp")
        self.kv = per_joint(d if kv is None else kv, self.nv, "kv")
        zero_ff = np.zeros(self.nv)
        for arr in (self.kp, self.kv, zero_ff):
            arr.setflags(write=False)  # shared with every ControlOutput
        self._constant_gains = Gains(self.kp, self.kv, zero_ff)
        self._enable_constant_fast(PositionController)

    def gains(self) -> Gains:
        """The constant gains (K_p [N m/rad], K_v [N m s/rad], v = 0 [N m]), read-only arrays."""
        return self._constant_gains

    def _params(self) -> dict:
        return {
            "bandwidth_hz": self.bandwidth_hz.tolist(),
            "damping_ratio": self.damping_ratio,
            "control_dt": self.control_dt,
            "kp": self.kp.tolist(),
            "kv": self.kv.tolist(),
        }
