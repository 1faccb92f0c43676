"""Result files: one episode's log (:class:`EpisodeLog`), where it lives, and what made it.

An episode is one ``.npz`` (arrays plus a JSON header with the metadata and the metrics,
no pickle). Campaigns put it at :func:`episode_path` and store :func:`run_key` in its
metadata, so a rerun reuses it only when it was made with the same scenario content,
controller configuration, coupling, target source and package version.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from compliant_hand import __version__
from compliant_hand.io import DataFileError, atomic_save_npz, load_npz


@dataclass
class EpisodeLog:
    """Time series of one episode (arrays) plus its metadata and metrics."""

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any]
    metrics: dict[str, float] = field(default_factory=dict)

    def save(self, path: str | Path) -> Path:
        """Write an ``.npz`` atomically (metadata and metrics as a JSON string, no pickle)."""
        header = json.dumps({"meta": self.meta, "metrics": self.metrics}, default=float)
        arrays = {**self.arrays, "header": np.array(header)}
        return atomic_save_npz(path, True, **arrays)  # type: ignore[arg-type]  # keywords are arrays, not `compress`

    @classmethod
    def load(cls, path: str | Path) -> EpisodeLog:
        """Read an episode written by :meth:`save`.

        Raises:
            DataFileError: the file is not an ``.npz`` archive, is truncated, or is an
                ``.npz`` without an episode header.
        """
        arrays = load_npz(path)
        try:
            header = json.loads(str(arrays.pop("header")))
            return cls(arrays, header["meta"], header["metrics"])
        except (KeyError, TypeError, ValueError):
            raise DataFileError(f"{path} is an .npz but not an episode (no episode header)") from None


def episode_path(out: Path, task: str, controller: str, seed: int, source: str = "scripted") -> Path:
    """Where one episode's log lives (``episodes/[SOURCE/]TASK/CONTROLLER/seed_S.npz``)."""
    base = out / "episodes" if source == "scripted" else out / "episodes" / source
    return base / task / controller / f"seed_{seed}.npz"


def run_key(task_name: str, controller: str, coupling: str, source: str) -> str:
    """What an episode file must have been made with to be reused on resume.

    The scenario's content hash, the controller's config file, the coupling, the target
    source (with the TeachNet weights' hash) and the package version: an episode made with
    anything else is run again.
    """
    from compliant_hand.controllers.registry import controller_config
    from compliant_hand.scenarios import load_scenario

    spec_hash = load_scenario(task_name).content_hash()
    config = json.dumps(controller_config(controller), sort_keys=True)
    key = f"{__version__}|{task_name}:{spec_hash}|{controller}:{config}|{coupling}|{source}"
    if source.startswith("teachnet"):  # the network's weights are part of the source
        from compliant_hand.vision.teachnet import SHIPPED

        key += ":" + hashlib.sha256(Path(SHIPPED).read_bytes()).hexdigest()[:16]
    return key


def stored_run_key(path: Path) -> str | None:
    """The run key in a result file's header (``.npz`` episode or ``.json`` record), None if unreadable."""
    if not path.is_file():
        return None
    try:
        if path.suffix == ".json":
            return json.loads(path.read_text()).get("run_key")
        header = json.loads(str(load_npz(path)["header"]))
        return header.get("meta", {}).get("run_key")
    except (OSError, ValueError, KeyError, AttributeError, DataFileError):
        return None  # unreadable, truncated or from an older layout: run it again
