"""Sensing faults: what a joint encoder does wrong to the state the controller measures.

:class:`SensorNoise` (Gaussian on q and q̇), :class:`Quantisation` (encoder resolution),
:class:`FrozenJoint` (one joint's reading sticks from ``t_start``).

Every hook here overrides only :meth:`~compliant_hand.hooks.PassThrough.sense`: q (nv,)
[rad] and q̇ (nv,) [rad/s] in, the same out.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from compliant_hand.faults._common import check as _check
from compliant_hand.hooks import PassThrough


class SensorNoise(PassThrough):
    """Gaussian noise on the measured q (std ``q_std`` rad) and q̇ (``v_std`` rad/s), every step."""

    name = "sensor_noise"

    def __init__(self, q_std: float = 0.005, v_std: float = 0.05):
        _check(q_std >= 0 and v_std >= 0, f"noise std must be >= 0, got {q_std}, {v_std}")
        self.q_std, self.v_std = float(q_std), float(v_std)
        self.reset(0)

    def reset(self, seed: int) -> None:  # noqa: D102
        self._rng = np.random.default_rng(seed)

    def sense(self, t, q, v):  # noqa: D102
        n = q.size
        return q + self._rng.normal(0.0, self.q_std, n), v + self._rng.normal(0.0, self.v_std, n)

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "q_std": self.q_std, "v_std": self.v_std}


class Quantisation(PassThrough):
    """Encoder resolution: q rounded to a multiple of ``resolution`` rad.

    The default is 12 bit per turn; q̇ is rounded to ``v_resolution`` rad/s when given
    (default: q̇ untouched).
    """

    name = "quantisation"

    def __init__(self, resolution: float = 2 * math.pi / 4096, v_resolution: float | None = None):
        _check(resolution > 0, f"resolution must be > 0 [rad], got {resolution}")
        _check(
            v_resolution is None or v_resolution > 0, f"v_resolution must be > 0 or None, got {v_resolution}"
        )
        self.resolution, self.v_resolution = float(resolution), v_resolution

    def sense(self, t, q, v):  # noqa: D102
        q = np.round(q / self.resolution) * self.resolution
        if self.v_resolution is not None:
            v = np.round(v / self.v_resolution) * self.v_resolution
        return q, v

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "resolution": self.resolution, "v_resolution": self.v_resolution}


class FrozenJoint(PassThrough):
    """Joint ``index``'s reading sticks from ``t_start`` s on: q holds its value then, q̇ reads 0."""

    name = "frozen_joint"

    def __init__(self, index: int, t_start: float = 0.5, joint_name: str | None = None):
        _check(index >= 0, f"index must be >= 0, got {index}")
        self.index, self.t_start, self.joint_name = int(index), float(t_start), joint_name
        self.reset(0)

    def reset(self, seed: int) -> None:  # noqa: D102
        self._value: float | None = None

    def sense(self, t, q, v):  # noqa: D102
        if t < self.t_start:
            return q, v
        if self._value is None:
            self._value = float(q[self.index])
        q, v = q.copy(), v.copy()
        q[self.index] = self._value
        v[self.index] = 0.0
        return q, v

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "index": self.index, "joint": self.joint_name, "t_start": self.t_start}
