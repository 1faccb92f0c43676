"""Episodes as a LeRobot dataset, v3.0 layout, written with pyarrow (no ``lerobot`` import).

::

    OUT/
      meta/info.json                              codebase_version "v3.0", fps, robot_type,
                                                  totals, splits, path templates, features
                                                  (dtype, shape, names per column)
      meta/stats.json                             per feature: min, max, mean, std, count
      meta/tasks.parquet                          task_index, task
      meta/episodes/chunk-000/file-000.parquet    one row per episode: episode_index, tasks,
                                                  length, data/chunk_index, data/file_index,
                                                  dataset_from_index, dataset_to_index,
                                                  meta/episodes/*, stats/<feature>/<stat>,
                                                  and controller, seed, source, success,
                                                  run_key, source_file
      data/chunk-000/file-000.parquet             one row per frame (all episodes, in order;
                                                  a new file after ~100 MB, a new chunk after
                                                  1000 files)

Frame columns: ``observation.state`` (q, nv), ``observation.velocity`` (v, nv),
``observation.object_pose`` (n_obj * 7), ``observation.contact_force`` (5: TH FF MF RF
LF), ``observation.stiffness``, ``observation.damping``, ``observation.effort`` (τ)
(nv each), ``action`` (the filtered joint target, nv), all float32 fixed-size lists;
``next.reward`` (float32), ``next.done``, ``next.success`` (bool), and LeRobot's
``timestamp`` (float32, s from the episode's start), ``frame_index``, ``episode_index``,
``index`` (frame in the dataset), ``task_index`` (int64). The task string is the task's
name. No videos (``video_path`` null). The folder is written beside ``OUT`` and renamed
into place when complete.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from compliant_hand.envs.progress import FINGERS
from compliant_hand.export.episodes import Episode, episode_frames, require

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000
DATA_FILES_SIZE_IN_MB = 100
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"

#: LeRobot column -> the signal of :func:`~compliant_hand.export.episodes.episode_frames`.
VECTOR_FEATURES = {
    "observation.state": "q",
    "observation.velocity": "v",
    "observation.object_pose": "object_pose",
    "observation.contact_force": "contact_force",
    "observation.stiffness": "stiffness",
    "observation.damping": "damping",
    "observation.effort": "tau",
    "action": "action",
}
INDEX_FEATURES = ("frame_index", "episode_index", "index", "task_index")


def features(ep: Episode) -> dict[str, dict[str, Any]]:
    """The ``features`` block of ``info.json`` for episodes like ``ep``."""
    meta = ep.log.meta
    joints = list(meta["joint_names"])
    n_obj = int(np.asarray(ep.log.arrays["objects"]).shape[1])
    objects = list(meta.get("object_bodies", []))[:n_obj] or [f"object{i}" for i in range(n_obj)]
    pose_names = [f"{o}.{c}" for o in objects for c in ("x", "y", "z", "qw", "qx", "qy", "qz")]
    names = {
        "observation.state": joints,
        "observation.velocity": joints,
        "observation.object_pose": pose_names,
        "observation.contact_force": list(FINGERS),
        "observation.stiffness": joints,
        "observation.damping": joints,
        "observation.effort": joints,
        "action": joints,
    }
    fps = int(round(ep.fps)) if abs(ep.fps - round(ep.fps)) < 1e-9 else ep.fps
    out: dict[str, dict[str, Any]] = {
        key: {"dtype": "float32", "shape": [len(names[key])], "names": names[key], "fps": fps}
        for key in VECTOR_FEATURES
    }
    out["next.reward"] = {"dtype": "float32", "shape": [1], "names": None, "fps": fps}
    out["next.done"] = {"dtype": "bool", "shape": [1], "names": None, "fps": fps}
    out["next.success"] = {"dtype": "bool", "shape": [1], "names": None, "fps": fps}
    out["timestamp"] = {"dtype": "float32", "shape": [1], "names": None, "fps": fps}
    for key in INDEX_FEATURES:
        out[key] = {"dtype": "int64", "shape": [1], "names": None, "fps": fps}
    return out


def _stats(values: np.ndarray) -> dict[str, Any]:
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 1:
        v = v[:, None]
    return {
        "min": v.min(axis=0).tolist(),
        "max": v.max(axis=0).tolist(),
        "mean": v.mean(axis=0).tolist(),
        "std": v.std(axis=0).tolist(),
        "count": [int(v.shape[0])],
    }


def _columns(frames: dict[str, np.ndarray], episode_index: int, start: int) -> dict[str, np.ndarray]:
    n = len(frames["t"])
    cols: dict[str, np.ndarray] = {
        key: frames[src].reshape(n, -1).astype(np.float32) for key, src in VECTOR_FEATURES.items()
    }
    cols["next.reward"] = frames["reward"].astype(np.float32)
    cols["next.done"] = frames["done"].astype(bool)
    cols["next.success"] = frames["success"].astype(bool)
    cols["timestamp"] = (frames["t"] - (frames["t"][0] if n else 0.0)).astype(np.float32)
    cols["frame_index"] = np.arange(n, dtype=np.int64)
    cols["episode_index"] = np.full(n, episode_index, dtype=np.int64)
    cols["index"] = np.arange(start, start + n, dtype=np.int64)
    cols["task_index"] = np.zeros(n, dtype=np.int64)
    return cols


def _table(pa, cols: dict[str, np.ndarray]):
    arrays = {}
    for key, value in cols.items():
        if value.ndim == 2:
            flat = pa.array(value.reshape(-1), type=pa.float32())
            arrays[key] = pa.FixedSizeListArray.from_arrays(flat, value.shape[1])
        else:
            arrays[key] = pa.array(value)
    return pa.table(arrays)


def write_lerobot(episodes: Sequence[Episode], out: str | Path, *, reward_hz: float = 10.0) -> Path:
    """Write ``episodes`` (already checked compatible) as a LeRobot v3.0 dataset folder ``out``."""
    pa = require("pyarrow")
    pq = require("pyarrow.parquet")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        feats = features(episodes[0])
        task_name = episodes[0].task
        rows: list[dict[str, Any]] = []
        all_cols: dict[str, list[np.ndarray]] = {k: [] for k in feats}
        pending: list[Any] = []  # tables of the current data file
        pending_bytes = 0
        file_no = 0
        start = 0

        def flush() -> None:
            nonlocal pending, pending_bytes, file_no
            if not pending:
                return
            path = tmp / DATA_PATH.format(
                chunk_index=file_no // CHUNKS_SIZE, file_index=file_no % CHUNKS_SIZE
            )
            path.parent.mkdir(parents=True, exist_ok=True)
            pq.write_table(pa.concat_tables(pending), path)
            pending, pending_bytes = [], 0
            file_no += 1

        for i, ep in enumerate(episodes):
            frames = episode_frames(ep, reward_hz)
            cols = _columns(frames, i, start)
            table = _table(pa, cols)
            if pending and pending_bytes + table.nbytes > DATA_FILES_SIZE_IN_MB * 1024 * 1024:
                flush()
            pending.append(table)
            pending_bytes += table.nbytes
            n = len(frames["t"])
            row: dict[str, Any] = {
                "episode_index": i,
                "tasks": [task_name],
                "length": n,
                "data/chunk_index": file_no // CHUNKS_SIZE,
                "data/file_index": file_no % CHUNKS_SIZE,
                "dataset_from_index": start,
                "dataset_to_index": start + n,
                "meta/episodes/chunk_index": 0,
                "meta/episodes/file_index": 0,
            }
            for key, value in cols.items():
                all_cols[key].append(value)
                for stat, v in _stats(value).items():
                    row[f"stats/{key}/{stat}"] = v
            meta = ep.log.meta
            row.update(
                controller=ep.controller,
                seed=int(meta["seed"]),
                source=str(meta.get("source")),
                success=bool(ep.log.metrics.get("success", 0.0) >= 1.0),
                run_key=str(meta.get("run_key", "")),
                source_file=ep.rel,
            )
            rows.append(row)
            start += n
        flush()

        meta_dir = tmp / "meta"
        episodes_path = tmp / EPISODES_PATH.format(chunk_index=0, file_index=0)
        episodes_path.parent.mkdir(parents=True, exist_ok=True)
        columns = {}
        for key in rows[0]:
            values = [r[key] for r in rows]
            if key == "tasks":
                columns[key] = pa.array(values, type=pa.list_(pa.string()))
            else:
                columns[key] = pa.array(values)
        pq.write_table(pa.table(columns), episodes_path)
        pq.write_table(
            pa.table({"task_index": pa.array([0], pa.int64()), "task": pa.array([task_name])}),
            meta_dir / "tasks.parquet",
        )
        stats = {key: _stats(np.concatenate(parts)) for key, parts in all_cols.items() if parts}
        (meta_dir / "stats.json").write_text(json.dumps(stats, indent=2) + "\n")
        first = episodes[0]
        info = {
            "codebase_version": CODEBASE_VERSION,
            "robot_type": str(first.log.meta.get("hand", "shadow_hand")),
            "total_episodes": len(episodes),
            "total_frames": start,
            "total_tasks": 1,
            "chunks_size": CHUNKS_SIZE,
            "data_files_size_in_mb": DATA_FILES_SIZE_IN_MB,
            "video_files_size_in_mb": 500,
            "fps": feats["timestamp"]["fps"],
            "splits": {"train": f"0:{len(episodes)}"},
            "data_path": DATA_PATH,
            "video_path": None,
            "features": feats,
            "compliant_hand": {
                "version": first.version,
                "task": task_name,
                "scenario_sha256": first.log.meta["task"].get("sha256"),
                "reward_hz": float(reward_hz),
                "env_id": f"compliant_hand/{task_name}-v0",
            },
        }
        (meta_dir / "info.json").write_text(json.dumps(info, indent=4) + "\n")
        if out.exists():
            shutil.rmtree(out) if out.is_dir() else out.unlink()
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
