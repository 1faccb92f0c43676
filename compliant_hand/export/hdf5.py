"""Episodes as one HDF5 file in robomimic's layout (h5py).

::

    data                      attrs: total (samples), env_args (JSON: env_name, type=2 (gym),
                              env_kwargs), fps, compliant_hand_version, task, obs_keys
      demo_0                  attrs: num_samples, model_file (the scene's MJCF, unless
                              --no-scene), controller, seed, source, success, run_key,
                              source_file (relative to RUN_DIR), metrics (JSON), meta (JSON)
        obs/q (T, nv)               hand joint positions [rad] (Pinocchio order, attrs names)
        obs/v (T, nv)               hand joint velocities [rad/s]
        obs/object_pose (T, n, 7)   objects' world position [m] and quaternion (w, x, y, z)
        obs/contact_force (T, 5)    normal force per fingertip link, TH FF MF RF LF [N]
        obs/stiffness (T, nv)       the controller's K_s [N m/rad]
        obs/damping (T, nv)         the controller's K_d [N m s/rad]
        obs/tau (T, nv)             the torque sent [N m]
        actions (T, nv)             the (filtered) joint target the controller tracked [rad]
        states (T, 2 nv + 7 n)      q, v and the flattened object poses (not the full MuJoCo
                                    state: the objects' velocities are not logged)
        rewards (T,)                progress reward (compliant_hand.export.episodes.episode_frames)
        dones (T,)                  1 on the last sample
      demo_1 ...
    mask/<controller>         names of the demos of each controller (robomimic filter keys)

Demos are numbered in the order task, controller, source, seed. The first four ``obs``
keys are the Gymnasium environment's observation. The file is written to a temporary
name beside ``out`` and renamed when complete.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from compliant_hand.export.episodes import Episode, env_args, episode_frames, json_attr, require, scene_mjcf

#: The per-sample signals written under ``obs/``.
OBS_KEYS = ("q", "v", "object_pose", "contact_force", "stiffness", "damping", "tau")


def write_hdf5(
    episodes: Sequence[Episode], out: str | Path, *, scene: bool = True, reward_hz: float = 10.0
) -> Path:
    """Write ``episodes`` (already checked compatible) to the HDF5 file ``out``; return its path."""
    h5py = require("h5py")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    mjcf = scene_mjcf(episodes[0]) if scene else None
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            data = f.create_group("data")
            masks: dict[str, list[str]] = {}
            total = 0
            for i, ep in enumerate(episodes):
                name = f"demo_{i}"
                fr = episode_frames(ep, reward_hz)
                n = len(fr["t"])
                g = data.create_group(name)
                obs = g.create_group("obs")
                for key in OBS_KEYS:
                    obs.create_dataset(key, data=fr[key])
                joint_names = list(ep.log.meta["joint_names"])
                for key in ("q", "v", "stiffness", "damping", "tau"):
                    obs[key].attrs["names"] = json_attr(joint_names)
                obs["contact_force"].attrs["names"] = json_attr(["TH", "FF", "MF", "RF", "LF"])
                obs["object_pose"].attrs["names"] = json_attr(list(ep.log.meta.get("object_bodies", [])))
                g.create_dataset("actions", data=fr["action"])
                g.create_dataset(
                    "states", data=np.hstack([fr["q"], fr["v"], fr["object_pose"].reshape(n, -1)])
                )
                g.create_dataset("rewards", data=fr["reward"])
                g.create_dataset("dones", data=fr["done"].astype(np.int64))
                g.create_dataset("t", data=fr["t"])
                meta = ep.log.meta
                g.attrs["num_samples"] = n
                if mjcf is not None:
                    g.attrs["model_file"] = mjcf
                g.attrs["controller"] = ep.controller
                g.attrs["seed"] = int(meta["seed"])
                g.attrs["source"] = str(meta.get("source"))
                g.attrs["success"] = float(ep.log.metrics.get("success", 0.0))
                g.attrs["run_key"] = str(meta.get("run_key", ""))
                g.attrs["source_file"] = ep.rel
                g.attrs["metrics"] = json_attr(ep.log.metrics)
                g.attrs["meta"] = json_attr(meta)
                masks.setdefault(ep.controller, []).append(name)
                total += n
            data.attrs["total"] = total
            data.attrs["env_args"] = json_attr(env_args(episodes))
            data.attrs["fps"] = episodes[0].fps
            data.attrs["reward_hz"] = float(reward_hz)
            data.attrs["task"] = episodes[0].task
            data.attrs["compliant_hand_version"] = episodes[0].version
            data.attrs["obs_keys"] = json_attr(list(OBS_KEYS))
            mask = f.create_group("mask")
            for controller, names in sorted(masks.items()):
                mask.create_dataset(controller, data=np.array(names, dtype="S"))
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return out
