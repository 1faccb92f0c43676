"""The scripted source: the scenario's demonstrator seen through a TeachNet-like stream.

The clean reference q_ref(t) (the demonstrator's key poses joined by minimum-jerk
segments, :class:`~compliant_hand.scenarios.demonstrator.Reference`) is perturbed the way
an image-driven teleoperation stream is: a constant bias per joint, fresh noise per
camera frame, sampled at the camera rate and delayed by the pipeline latency (the
scenario's ``teleop:`` block).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from compliant_hand.scenarios.demonstrator import Reference
from compliant_hand.scenarios.scenario import Teleop


class TeleopTargets:
    """TeachNet-like targets: bias + noise, sampled at the camera rate, delayed.

    The target at time t is ``q_ref(t_f − latency) + bias + n_f`` where ``t_f`` is the
    time of the latest camera frame (frames at ``k / rate_hz``) and ``n_f`` the noise drawn
    for that frame. Joints not in ``perturbed`` (the fingers the task does not use, and
    the wrist) get no bias or noise.

    Args:
        reference: the clean reference.
        teleop: perturbation parameters (bias_std, noise_std [rad], rate_hz [Hz], latency [s]).
        seed: random seed (bias and noise).
        nv: number of joints.
        perturbed: boolean mask (nv,) of the joints that are perturbed.
    """

    def __init__(self, reference: Reference, teleop: Teleop, seed: int, nv: int, perturbed: np.ndarray):
        self.reference, self.teleop, self.seed, self.nv = reference, teleop, int(seed), nv
        self.mask = np.asarray(perturbed, dtype=bool)
        self.rate_hz = teleop.rate_hz  # camera frames per second
        self.restart()

    def restart(self) -> None:
        """Start the stream of ``seed`` again: the same bias, the same noise frame by frame."""
        rng = np.random.default_rng(self.seed)
        self.bias = rng.normal(0.0, self.teleop.bias_std, self.nv) * self.mask
        self._rng = rng
        self._frame = -1
        self._current = np.zeros(self.nv)

    def __call__(self, t: float) -> np.ndarray:
        """Target at time ``t`` [s] (nv,) [rad]: the latest camera frame's perturbed reference.

        Read-only: the same array is returned until the next camera frame (a new one then).
        """
        frame = math.floor(t * self.rate_hz + 1e-9)
        if frame != self._frame:
            t_frame = frame / self.rate_hz
            noise = self._rng.normal(0.0, self.teleop.noise_std, self.bias.size) * self.mask
            current = self.reference(max(0.0, t_frame - self.teleop.latency)) + self.bias + noise
            current.setflags(write=False)
            self._current, self._frame = current, frame
        return self._current


class ScriptedSource(TeleopTargets):
    """The task's TeachNet-like demonstrator stream for one trial seed.

    Args:
        task: the :class:`~compliant_hand.scenarios.task.Task` (its reference, teleop
            parameters and perturbed joints).
        seed: the trial seed (draws the bias and the noise stream); :meth:`reset`
            restarts the same stream.
    """

    name = "scripted"

    def __init__(self, task, seed: int = 0):
        super().__init__(task.reference, task.spec.teleop, seed, task.hand.nv, task.perturbed_joints)
        self.task = task

    def reset(self) -> None:  # noqa: D102
        self.restart()

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "seed": self.seed, **self.task.spec.teleop.as_dict()}
