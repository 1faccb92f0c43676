"""Actuation faults: what the motors do wrong to the torque that reaches the plant.

:class:`TorqueSaturation` (the torque that reaches the plant is clipped at a fraction of
the effort limit), :class:`DeadJoint` (one joint gets zero torque).

Every hook here overrides only :meth:`~compliant_hand.hooks.PassThrough.actuate`: torques
(nv,) [N m] in, the same out.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from compliant_hand.faults._common import check as _check
from compliant_hand.hooks import PassThrough


class TorqueSaturation(PassThrough):
    """The motors deliver at most ``fraction`` × ``effort_limit`` (per joint) [N m]."""

    name = "torque_saturation"

    def __init__(self, effort_limit: Sequence[float] | np.ndarray, fraction: float = 0.5):
        _check(0 <= fraction <= 1, f"fraction must be in [0, 1], got {fraction}")
        self.effort_limit = np.asarray(effort_limit, dtype=float)
        self.fraction = float(fraction)
        self._limit = self.fraction * self.effort_limit

    def actuate(self, t, tau):  # noqa: D102
        return np.clip(tau, -self._limit, self._limit)

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "fraction": self.fraction}


class DeadJoint(PassThrough):
    """Joint ``index`` gets zero torque (a dead motor or a snapped tendon)."""

    name = "dead_joint"

    def __init__(self, index: int, joint_name: str | None = None):
        _check(index >= 0, f"index must be >= 0, got {index}")
        self.index, self.joint_name = int(index), joint_name

    def actuate(self, t, tau):  # noqa: D102
        tau = np.array(tau, dtype=float)
        tau[self.index] = 0.0
        return tau

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "index": self.index, "joint": self.joint_name}
