"""The joint data a :class:`~compliant_hand.hand_model.model.HandModel` reads from its Pinocchio model."""

from __future__ import annotations

from typing import Any

import numpy as np


class JointData:
    """Sizes, limits and joint parameters of ``self.model`` (a ``pinocchio.Model``), as copies."""

    model: Any  # the pinocchio.Model (set by HandModel)

    @property
    def nq(self) -> int:
        """Number of configuration variables."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of joints (velocity variables)."""
        return self.model.nv

    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits (nv,) [rad]."""
        return self.model.lowerPositionLimit.copy()

    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits (nv,) [rad]."""
        return self.model.upperPositionLimit.copy()

    @property
    def effort_limit(self) -> np.ndarray:
        """Joint torque limits (nv,) [N m]."""
        return self.model.effortLimit.copy()

    @property
    def velocity_limit(self) -> np.ndarray:
        """Joint velocity limits (nv,) [rad/s]."""
        return self.model.velocityLimit.copy()

    @property
    def damping(self) -> np.ndarray:
        """Viscous joint damping from the description (nv,) [N m s/rad]."""
        return self.model.damping.copy()

    @property
    def friction(self) -> np.ndarray:
        """Coulomb friction (MuJoCo ``frictionloss``) from the description (nv,) [N m]."""
        return self.model.friction.copy()

    @property
    def armature(self) -> np.ndarray:
        """Rotor inertia added to M(q)'s diagonal (nv,) [kg m^2]."""
        return self.model.armature.copy()

    @property
    def gravity_vector(self) -> np.ndarray:
        """Gravity in the base frame (3,) [m/s^2]."""
        return self.model.gravity.linear.copy()
