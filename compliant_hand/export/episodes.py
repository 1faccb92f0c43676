"""The episodes of a run folder, checked for one dataset, and their per-sample signals.

Shared by the writers (:mod:`compliant_hand.export.hdf5`, :mod:`compliant_hand.export.lerobot`):
:func:`find_episodes`, :func:`check_compatible`, :func:`episode_frames` (what both formats
store per logged sample), :func:`env_args`, :func:`scene_mjcf`.
"""

from __future__ import annotations

import json
import warnings
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from compliant_hand.envs.progress import FINGERS, finger_forces_from_log, progress
from compliant_hand.exceptions import CompliantHandError
from compliant_hand.results import EpisodeLog

#: Default rate of the progress reward in the exported data [Hz] (see :func:`episode_frames`).
REWARD_HZ = 10.0


class ExportError(CompliantHandError, ValueError):
    """A dataset cannot be exported from these episodes; the one-line message says why."""


@dataclass
class Episode:
    """One episode log to export and where it came from."""

    path: Path
    rel: str
    log: EpisodeLog

    @property
    def task(self) -> str:
        """The task's name."""
        return str(self.log.meta["task"]["name"])

    @property
    def controller(self) -> str:
        """The controller's name."""
        return str(self.log.meta["controller"])

    @property
    def version(self) -> str:
        """The compliant_hand version that made the episode (from its run key; ``unknown`` if none)."""
        key = self.log.meta.get("run_key")
        return str(key).split("|", 1)[0] if key else "unknown"

    @property
    def fps(self) -> float:
        """Logged samples per second."""
        return 1.0 / (float(self.log.meta["timestep"]) * int(self.log.meta["log_every"]))


def find_episodes(
    run_dir: str | Path, *, task: str | None = None, controllers: Sequence[str] | None = None
) -> list[Episode]:
    """Every episode log under ``run_dir`` (optionally of one task and some controllers), in a stable order.

    Raises:
        ExportError: ``run_dir`` is not a folder, holds no episode log (after the filter),
            or an episode file is unreadable (named).
    """
    root = Path(run_dir)
    if not root.is_dir():
        raise ExportError(f"{root} is not a folder (give a campaign folder such as out/compare)")
    found: list[Episode] = []
    for path in sorted(root.rglob("*.npz")):
        if any(part.startswith(".") for part in path.relative_to(root).parts):
            continue  # temp files of an atomic write in progress
        try:
            log = EpisodeLog.load(path)
        except KeyError:  # an .npz without the episode header: not an episode log
            continue
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise ExportError(f"{path}: not a readable episode log ({exc})") from None
        if not isinstance(log.meta, dict) or "task" not in log.meta or "t" not in log.arrays:
            continue
        found.append(Episode(path, path.relative_to(root).as_posix(), log))
    if not found:
        raise ExportError(f"no episode logs (*.npz from compliant-hand run/compare) under {root}")
    tasks = sorted({e.task for e in found})
    if task is not None:
        found = [e for e in found if e.task == task]
        if not found:
            raise ExportError(f"no episodes of task {task!r} under {root}; it holds {', '.join(tasks)}")
    if controllers:
        have = sorted({e.controller for e in found})
        found = [e for e in found if e.controller in set(controllers)]
        if not found:
            raise ExportError(f"no episodes of controllers {list(controllers)} under {root}; it holds {have}")
    found.sort(
        key=lambda e: (e.task, e.controller, str(e.log.meta.get("source")), int(e.log.meta["seed"]), e.rel)
    )
    return found


def check_compatible(episodes: Sequence[Episode]) -> None:
    """Refuse episodes that cannot share one dataset (tasks, scenario contents, versions, hands, rates)."""
    if not episodes:
        raise ExportError("no episodes to export")

    def one(what: str, values: dict[str, list[str]], hint: str) -> None:
        if len(values) > 1:
            parts = "; ".join(
                f"{v} ({len(files)} episodes, e.g. {files[0]})" for v, files in sorted(values.items())
            )
            raise ExportError(f"episodes of different {what} cannot share one dataset: {parts}; {hint}")

    def group(fn) -> dict[str, list[str]]:
        out: dict[str, list[str]] = {}
        for e in episodes:
            out.setdefault(str(fn(e)), []).append(e.rel)
        return out

    one("tasks", group(lambda e: e.task), "pick one with --task")
    one(
        "scenario versions",
        group(lambda e: f"v{e.log.meta['task'].get('version')} sha256 {e.log.meta['task'].get('sha256')}"),
        "rerun the old episodes or export them separately",
    )
    one(
        "compliant_hand versions",
        group(lambda e: e.version),
        "rerun the old episodes or export them separately",
    )
    one("hands", group(lambda e: e.log.meta.get("hand")), "export each hand separately")
    one("joint orders", group(lambda e: ",".join(e.log.meta["joint_names"])), "export them separately")
    one("sample rates", group(lambda e: f"{e.fps:g} Hz"), "export them separately")


def episode_frames(ep: Episode, reward_hz: float = REWARD_HZ) -> dict[str, np.ndarray]:
    """The per-sample signals of one episode (T rows each, float64).

    ``q``, ``v`` (nv) hand state [rad, rad/s]; ``object_pose`` (n_obj, 7) [m, quaternion
    w x y z]; ``contact_force`` (5) normal force per fingertip link, TH FF MF RF LF [N];
    ``stiffness``, ``damping`` (nv) the controller's K_s, K_d; ``tau`` (nv) the torque
    sent [N m]; ``action`` (nv) the filtered target the controller tracked [rad];
    ``reward``: the increase of the task's progress metric
    (:mod:`compliant_hand.envs.progress`) over each 1/``reward_hz`` s interval, on the
    sample that ends it (0 elsewhere; the sum is the episode's metric); ``done``: 1 on the
    last sample; ``success``: the episode's success on every sample.
    """
    a, meta = ep.log.arrays, ep.log.meta
    t = np.asarray(a["t"], float)
    n = len(t)
    frames = {
        "t": t,
        "q": np.asarray(a["q"], float),
        "v": np.asarray(a["v"], float),
        "object_pose": np.asarray(a["objects"], float).reshape(n, -1, 7),
        "contact_force": finger_forces_from_log(a, meta),
        "stiffness": np.asarray(a["stiffness"], float),
        "damping": np.asarray(a["damping"], float),
        "tau": np.asarray(a["tau"], float),
        "action": np.asarray(a["q_des"], float),
    }
    frames["reward"] = _rewards(ep, reward_hz)
    done = np.zeros(n)
    if n:
        done[-1] = 1.0
    frames["done"] = done
    frames["success"] = np.full(n, float(ep.log.metrics.get("success", 0.0)))
    return frames


def _rewards(ep: Episode, reward_hz: float) -> np.ndarray:
    a, meta = ep.log.arrays, ep.log.meta
    t = np.asarray(a["t"], float)
    n = len(t)
    out = np.zeros(n)
    if n == 0:
        return out
    if not reward_hz > 0:
        raise ExportError(f"reward rate must be > 0 Hz, got {reward_hz!r}")
    every = max(1, int(round(ep.fps / reward_hz)))
    ends = sorted({*range(every - 1, n, every), n - 1})
    success = meta["task"]["success"]
    ct = np.asarray(a["contact_t"], float)
    per_sample = [k for k, v in a.items() if not k.startswith("contact_") and np.ndim(v) >= 1 and len(v) == n]
    contact = [k for k in a if k.startswith("contact_")]
    previous = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # metrics of very short prefixes
        for i in ends:
            prefix = {k: a[k][: i + 1] for k in per_sample}
            rows = ct <= t[i] + 1e-12
            prefix.update({k: np.asarray(a[k])[rows] for k in contact})
            value = progress(success, prefix, meta)["progress"]
            out[i] = value - previous
            previous = value
    return out


def env_args(episodes: Sequence[Episode]) -> dict[str, Any]:
    """The ``env_args`` of robomimic: the Gymnasium id and keyword arguments that replay these episodes."""
    first = episodes[0]
    controllers = sorted({e.controller for e in episodes})
    return {
        "env_name": f"compliant_hand/{first.task}-v0",
        "type": 2,  # robomimic EnvType.GYM_TYPE
        "env_kwargs": {
            "task": first.task,
            "controller": controllers[0] if len(controllers) == 1 else None,
            "action": "joints",
            "action_hz": first.fps,
            "coupling": first.log.meta.get("coupling", "none"),
        },
        "env_version": first.version,
    }


def scene_mjcf(ep: Episode) -> str:
    """The MJCF of the episode's scene (hand + task objects) as the plant compiled it.

    Built from the installed scenario, which must be the content the episode was made with.

    Raises:
        ExportError: the scenario is not found, or its content hash differs from the episode's.
    """
    from compliant_hand.scenarios import make_task
    from compliant_hand.sim.scene import build_scene_spec, quiet_empty_prefix

    meta = ep.log.meta
    try:
        task = make_task(ep.task, coupling=meta.get("coupling", "none"))
    except CompliantHandError as exc:
        raise ExportError(f"cannot rebuild the scene of {ep.rel}: {exc}; export with --no-scene") from None
    want, have = meta["task"].get("sha256"), task.spec.content_hash()
    if want != have:
        raise ExportError(
            f"{ep.rel} was made with scenario {ep.task} sha256 {want}, the installed one is {have}; "
            "rerun the episodes, or export with --no-scene"
        )
    hand, spec = task.hand, task.spec
    fixed = {name: float(task.q0[hand.joint_index(name)]) for name in spec.fixed_joints}
    scene = build_scene_spec(
        hand, spec.scene_xml(), coupling=task.coupling, timestep=task.sim.timestep, fixed_joints=fixed
    )
    with quiet_empty_prefix(silence_all=True):  # the XML round-trips here
        scene.compile()
        return scene.to_xml()


def require(module: str) -> Any:
    """Import an optional dependency of the export extra, or raise a one-line error naming the extra."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise ExportError(
            f"the export needs the 'export' extra ({module} is not installed): "
            "pip install 'compliant_hand[export]'"
        ) from None


def json_attr(value: Any) -> str:
    """JSON text of a metadata value (numpy values allowed)."""
    from compliant_hand.io import _json_default

    return json.dumps(value, sort_keys=True, default=_json_default)


__all__ = [
    "FINGERS",
    "Episode",
    "ExportError",
    "check_compatible",
    "episode_frames",
    "env_args",
    "find_episodes",
    "scene_mjcf",
]
