"""Episode datasets for learning tools: a campaign's episode logs as HDF5 (robomimic) or LeRobot v3.

``compliant-hand export RUN_DIR --format hdf5|lerobot --out PATH`` reads every episode log
(``*.npz`` written by :class:`~compliant_hand.results.EpisodeLog`) under ``RUN_DIR`` and
writes one dataset (needs the ``export`` extra: h5py, pyarrow):

* :mod:`compliant_hand.export.hdf5`: robomimic's layout, one ``data/demo_i`` per episode;
* :mod:`compliant_hand.export.lerobot`: LeRobot's dataset v3.0 layout (parquet + JSON),
  written with pyarrow; the ``lerobot`` package is not needed.

One dataset holds one task, made with one scenario content and one package version
(:func:`check_compatible`); pick the task of a campaign folder with ``task=`` and the
controllers with ``controllers=``. Per logged sample (100 Hz) both formats hold the same
signals (:func:`episode_frames`): the hand state, the objects' poses, the fingertip
contact forces, the controller's gains and torque, the target it tracked (the action),
and the progress reward of :mod:`compliant_hand.envs.progress`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from compliant_hand.export.episodes import (
    REWARD_HZ,
    Episode,
    ExportError,
    check_compatible,
    episode_frames,
    find_episodes,
)

#: The export formats.
FORMATS = ("hdf5", "lerobot")


def export(
    run_dir: str | Path,
    fmt: str,
    out: str | Path,
    *,
    task: str | None = None,
    controllers: Sequence[str] | None = None,
    scene: bool = True,
    overwrite: bool = False,
    reward_hz: float = REWARD_HZ,
) -> dict[str, Any]:
    """Export the episodes under ``run_dir`` as ``fmt`` (``hdf5``, ``lerobot``) to ``out``; return a summary.

    Raises:
        ExportError: unknown format, ``out`` exists (without ``overwrite``), no episodes,
            or episodes that cannot share one dataset (:func:`check_compatible`).
    """
    if fmt not in FORMATS:
        raise ExportError(f"unknown export format {fmt!r}; valid: {', '.join(FORMATS)}")
    out = Path(out)
    if out.exists() and not overwrite:
        raise ExportError(f"{out} exists; remove it or pass --overwrite")
    episodes = find_episodes(run_dir, task=task, controllers=controllers)
    check_compatible(episodes)
    if fmt == "hdf5":
        from compliant_hand.export.hdf5 import write_hdf5

        write_hdf5(episodes, out, scene=scene, reward_hz=reward_hz)
    else:
        from compliant_hand.export.lerobot import write_lerobot

        write_lerobot(episodes, out, reward_hz=reward_hz)
    return {
        "format": fmt,
        "out": str(out),
        "task": episodes[0].task,
        "episodes": len(episodes),
        "frames": int(sum(len(e.log.arrays["t"]) for e in episodes)),
        "controllers": sorted({e.controller for e in episodes}),
    }


__all__ = [
    "FORMATS",
    "Episode",
    "ExportError",
    "check_compatible",
    "episode_frames",
    "export",
    "find_episodes",
]
