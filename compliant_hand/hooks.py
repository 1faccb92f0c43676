"""What can be plugged into the episode loop: hooks that alter a stage, observers that watch.

* An :class:`EpisodeHook` changes a signal on its way through the loop: the target the
  controller receives, the joint state it measures, the torque that reaches the plant
  (the faults of :mod:`compliant_hand.faults` are hooks). Hooks compose in order.
* An :class:`EpisodeObserver` only reads: it is told when the episode starts, at every
  logged sample (state, controller output, contacts) and when it ends with the log (the
  meshcat viewer of :mod:`compliant_hand.viz.viewer` is an observer).

Both have pass-through base classes (:class:`PassThrough`, :class:`Observer`), so a
plug-in overrides only the stages it cares about.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    from compliant_hand.controllers import ControlOutput
    from compliant_hand.results import EpisodeLog
    from compliant_hand.sim import Contact


class EpisodeHook(Protocol):
    """Something that alters one stage of the loop (a fault, a disturbance).

    Every method has a pass-through default in :class:`PassThrough`; a hook overrides the
    stages it changes. Hooks compose in order (the first one sees the clean signal).
    """

    def reset(self, seed: int) -> None:
        """Start an episode (draw the random parameters)."""

    def target(self, t: float, q_des: np.ndarray) -> np.ndarray:
        """Alter the target the controller receives (nv,) [rad]; may return NaN entries."""

    def sense(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Alter the joint state the controller measures: q (nv,) [rad], v (nv,) [rad/s]."""

    def actuate(self, t: float, tau: np.ndarray) -> np.ndarray:
        """Alter the torque that reaches the plant (nv,) [N m]."""

    def params(self) -> dict[str, Any]:
        """JSON-serialisable description, written into the result files."""


class PassThrough:
    """Base class for hooks: every stage passes its input through unchanged."""

    name = "none"

    def reset(self, seed: int) -> None:  # noqa: D102
        pass

    def target(self, t: float, q_des: np.ndarray) -> np.ndarray:  # noqa: D102
        return q_des

    def sense(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # noqa: D102
        return q, v

    def actuate(self, t: float, tau: np.ndarray) -> np.ndarray:  # noqa: D102
        return tau

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name}


class EpisodeObserver(Protocol):
    """Something that watches the loop without changing it (a viewer, a progress display)."""

    def start(self, task: Any) -> None:
        """The episode starts; ``task`` has just been reset."""

    def sample(self, t: float, task: Any, out: ControlOutput, contacts: Sequence[Contact]) -> None:
        """One logged sample at time ``t`` [s]: the plant's state is ``task.sim.data``.

        ``out`` is the controller's output of this step (``out.tau`` the torque sent to the
        plant [N m]); ``contacts`` are the hand's contacts after the step.
        """

    def end(self, log: EpisodeLog) -> None:
        """The episode ended (also after Ctrl-C) with this log."""


class Observer:
    """Base class for observers: every notification is ignored."""

    def start(self, task: Any) -> None:  # noqa: D102
        pass

    def sample(self, t: float, task: Any, out: ControlOutput, contacts: Sequence[Contact]) -> None:  # noqa: D102
        pass

    def end(self, log: EpisodeLog) -> None:  # noqa: D102
        pass
