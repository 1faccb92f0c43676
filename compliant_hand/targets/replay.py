"""The replay source: a recorded episode's target stream played back."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from compliant_hand.exceptions import CompliantHandError
from compliant_hand.results import EpisodeLog


class ReplaySource:
    """A recorded target stream: an episode's logged ``q_des`` (zero-order hold in time).

    Args:
        path: an episode ``.npz`` written by :meth:`~compliant_hand.results.EpisodeLog.save`.
        joint_names: the hand's joint order; the recording must have been made with the same.

    Attributes:
        duration: time of the last recorded sample [s].
    """

    name = "replay"

    def __init__(self, path: str | Path, joint_names: Sequence[str] | None = None):
        path = Path(path)
        if not path.is_file():
            raise CompliantHandError(f"replay file {path} does not exist")
        log = EpisodeLog.load(path)
        if "q_des" not in log.arrays or len(log.arrays["q_des"]) == 0:
            raise CompliantHandError(f"{path} has no recorded target stream (q_des)")
        names = log.meta.get("joint_names")
        if joint_names is not None and names is not None and list(names) != list(joint_names):
            raise CompliantHandError(
                f"{path} was recorded with joints {names}, the hand has {list(joint_names)}"
            )
        self.path = path
        self.t = np.asarray(log.arrays["t"], float)
        self.q_des = np.asarray(log.arrays["q_des"], float)
        self.duration = float(self.t[-1])

    def reset(self) -> None:  # noqa: D102
        pass

    def __call__(self, t: float) -> np.ndarray:  # noqa: D102
        i = int(np.searchsorted(self.t, t + 1e-12, side="right")) - 1
        return self.q_des[max(i, 0)].copy()

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "file": self.path.name}
