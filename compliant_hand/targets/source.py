"""The target-source contract: what every stage that produces joint targets provides.

A target source turns "what the operator wants" into a joint target for the controller,
at the control rate::

    src.reset()                 # start of an episode (rewinds clocks, noise streams)
    q_des = src(t)              # t: episode time [s], non-decreasing between resets
    src.close()                 # optional: release a device

``src(t)`` returns a :data:`JointTarget`: an array (nv,) [rad] in the hand's joint order,
or ``None`` when there is no usable frame (the camera has no new image yet, the image
has no hand in range, the network output is not finite). A missing frame is never
encoded as NaN: the episode loop then holds the last target and tells the controller it
is not fresh (``fresh=False``), so the target watchdog sees the gap. Values are not
clipped here: the controller's target filter clips to the joint limits and counts it.

A source has a ``name`` (written into the episode's metadata) and ``params()`` (a
JSON-serialisable description).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

#: A joint target (nv,) [rad], or None for "no usable frame: hold the last target".
JointTarget = np.ndarray | None


@runtime_checkable
class TargetSource(Protocol):
    """Anything the episode loop can read joint targets from (see the module docstring)."""

    name: str

    def reset(self) -> None:
        """Start an episode."""

    def __call__(self, t: float) -> JointTarget:
        """The target at episode time ``t`` [s], or None when there is no usable frame."""

    def params(self) -> dict[str, Any]:
        """JSON-serialisable description for result files."""
