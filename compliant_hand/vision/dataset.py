"""Paired human/robot depth data for TeachNet: generation (resumable shards) and loading.

``compliant-hand teachnet dataset --pairs N --out DIR --workers W``

* One shard = one subject (a sampled :class:`~compliant_hand.vision.human_hand.HandShape`)
  with ``--per-subject`` frames; shard ``i`` is fully determined by ``(seed, i)``, so a
  re-run regenerates exactly the same content.
* Per frame: a pose from the v3 prior (:mod:`~compliant_hand.vision.pose_prior`) ->
  keypoints -> :class:`Retargeter` (frames whose retargeted Shadow pose still
  self-collides, or whose fingertip residual exceeds ``MAX_TIP_ERROR``, are dropped and
  redrawn) -> :func:`~compliant_hand.vision.views.render_pair`: human depth (sensor noise)
  from one camera of the operating cone, robot depth (clean) from ``views`` cameras (view 0
  = the human's) -> :func:`~compliant_hand.vision.render.preprocess` -> uint8 100x100 each.
* Held-out shards (test, then val) are generated first. Every shard carries its
  ``data_version``; :func:`load_split` refuses a shard whose version differs from the
  manifest's (old and new shards are never mixed silently).
* Shards are written atomically (temp file + rename) and then recorded in
  ``manifest.json`` (also atomic); a killed run resumes by skipping shards already in
  the manifest whose file exists, so nothing is lost or duplicated.
* Split by subject: ``subject % 10 == 0`` -> test, ``== 1`` -> val, else train.

Shard arrays: ``human`` (n,100,100) uint8, ``robot`` (n,views,100,100) uint8, ``joints``
(n,22) float32 in ``TEACHNET_JOINTS`` order [rad], ``subject`` (n,) int32, ``keypoints``
(n,21,3) float32 (hand frame, m), ``camera`` (n,views,6) float32, ``tip_error`` (n,)
float32, ``pose`` (n,20) float32 (human pose), ``family`` (n,) int8 (index into
``pose_prior.FAMILIES``), ``data_version`` (scalar string).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from compliant_hand.exceptions import InvalidParameterError, ModelLoadError
from compliant_hand.io import atomic_save_npz, atomic_write_json, load_npz
from compliant_hand.vision import TEACHNET_JOINTS

DATA_VERSION = "teachnet-synth-v3"  # v3: pose prior v3 (vision.pose_prior), 3 robot views per pair
ROBOT_VIEWS = 3
MAX_TIP_ERROR = 0.02  # [m]
SPLITS = ("train", "val", "test")


def split_of(subject: int) -> str:
    """The split of a subject id: ``test`` (id % 10 == 0), ``val`` (== 1) or ``train``."""
    return "test" if subject % 10 == 0 else "val" if subject % 10 == 1 else "train"


_WORKER: dict = {}


def _worker_state():
    if not _WORKER:
        from compliant_hand.hand_model import HandModel
        from compliant_hand.vision.render import HumanRenderer, RobotRenderer
        from compliant_hand.vision.retarget import Retargeter

        hand = HandModel.shadow_hand()
        robot = RobotRenderer(hand)
        _WORKER.update(hand=hand, robot=robot, human=HumanRenderer(), rt=Retargeter(hand, robot.model))
    return _WORKER


def generate_shard(seed: int, subject: int, n: int, views: int = ROBOT_VIEWS) -> tuple[dict, dict]:
    """Generate one subject's frames; returns (arrays, info)."""
    from compliant_hand.vision import human_hand as hh
    from compliant_hand.vision.pose_prior import FAMILIES, sample_pose_v3
    from compliant_hand.vision.views import render_pair

    st = _worker_state()
    rng = np.random.default_rng([seed, subject])
    shape = hh.HandShape.sample(rng)
    st["human"].set_shape(shape)
    out: dict[str, list[Any]] = {
        k: [] for k in ("human", "robot", "joints", "keypoints", "camera", "tip_error", "pose", "family")
    }
    dropped = {"collision": 0, "residual": 0, "no_hand": 0}
    attempts = 0
    while len(out["joints"]) < n and attempts < 4 * n:
        attempts += 1
        pose, family = sample_pose_v3(rng)
        kp = hh.keypoints(shape, pose)
        res = st["rt"].retarget(kp)
        if res.collides:
            dropped["collision"] += 1
            continue
        if res.tip_error > MAX_TIP_ERROR:
            dropped["residual"] += 1
            continue
        pair = render_pair(st, kp, res.q, rng, views)
        if pair is None:
            dropped["no_hand"] += 1
            continue
        out["human"].append(pair[0])
        out["robot"].append(pair[1])  # (views, 100, 100); view 0 = the human image's camera
        out["joints"].append(res.q22.astype(np.float32))
        out["keypoints"].append(kp.astype(np.float32))
        out["camera"].append(pair[2])
        out["pose"].append(pose.astype(np.float32))
        out["family"].append(np.int8(FAMILIES.index(family)))
        out["tip_error"].append(np.float32(res.tip_error))
    arrays = {k: np.stack(v) if v else np.zeros((0,)) for k, v in out.items()}
    arrays["subject"] = np.full(len(out["joints"]), subject, dtype=np.int32)
    arrays["data_version"] = np.array(DATA_VERSION)
    info = {
        "subject": subject,
        "frames": len(out["joints"]),
        "attempts": attempts,
        "dropped": dropped,
        "split": split_of(subject),
        "shape": shape.to_dict(),
    }
    return arrays, info


def _job(args) -> tuple[dict, dict]:
    """One shard on any executor; returns ``(info, arrays)``: the driver writes the file."""
    seed, subject, n, name = args[:4]
    t0 = time.time()
    arrays, info = generate_shard(seed, subject, n, *args[4:5])
    info["file"] = name
    info["seconds"] = round(time.time() - t0, 2)
    return info, arrays


def build_dataset(
    out: str | Path,
    pairs: int,
    *,
    workers: int = 1,
    per_subject: int = 200,
    seed: int = 0,
    progress: bool = True,
    views: int = ROBOT_VIEWS,
    executor=None,
    ray_address: str | None = None,
) -> dict:
    """Generate (or resume) a dataset of about ``pairs`` frames in ``out``; returns the manifest.

    ``executor`` (``serial``, ``process`` or ``ray`` with ``ray_address``; default: this
    process for one worker, else a pool of ``workers``) generates the shards; this process
    writes each shard and the manifest as it arrives, so a kill loses no finished shard.
    """
    if pairs < 1 or per_subject < 1 or workers < 1:
        raise InvalidParameterError(
            f"pairs, per_subject and workers must be >= 1, got {pairs}, {per_subject}, {workers}"
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    mpath = out / "manifest.json"
    n_subjects = -(-pairs // per_subject)
    config = {
        "data_version": DATA_VERSION,
        "seed": seed,
        "per_subject": per_subject,
        "joints": list(TEACHNET_JOINTS),
        "views": views,
    }
    from compliant_hand.vision.pose_prior import PRIOR_VERSION
    from compliant_hand.vision.render import PREPROCESS_VERSION

    config["pose_prior"] = PRIOR_VERSION

    config["preprocess"] = PREPROCESS_VERSION
    if mpath.exists():
        manifest = json.loads(mpath.read_text())
        old = {k: manifest.get(k) for k in config}
        if old != config:
            raise InvalidParameterError(f"{mpath} was made with a different configuration: {old} != {config}")
    else:
        manifest = dict(config, shards={})
    done = {int(k) for k, v in manifest["shards"].items() if (out / v["file"]).exists()}
    # held-out subjects first (test, then val), so that evaluation can start early
    order = sorted(range(n_subjects), key=lambda s: (SPLITS[::-1].index(split_of(s)), s))
    todo = [(seed, s, per_subject, f"shard_{s:05d}.npz", views) for s in order if s not in done]
    manifest["subjects"] = n_subjects
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_subjects, initial=len(done), unit="shard", desc="teachnet dataset")

    def record(job, result):
        info, arrays = result
        atomic_save_npz(out / info["file"], **arrays)
        manifest["shards"][str(info["subject"])] = info
        manifest["frames"] = sum(v["frames"] for v in manifest["shards"].values())
        atomic_write_json(mpath, manifest)
        if bar is not None:
            bar.update(1)
            bar.set_postfix(frames=manifest["frames"])

    from compliant_hand.executors import execute

    if executor is None and ray_address is None:
        executor = "serial" if workers == 1 else "process"
    execute(
        _job,
        todo,
        workers=workers,
        progress=False,
        executor=executor,
        ray_address=ray_address,
        on_result=record,
    )
    if bar is not None:
        bar.close()
    manifest["frames"] = sum(v["frames"] for v in manifest["shards"].values())
    atomic_write_json(mpath, manifest)
    return manifest


def load_split(data: str | Path, split: str, *, max_frames: int | None = None) -> dict[str, np.ndarray]:
    """Concatenate the shards of one split (``train``/``val``/``test``); never unpickles."""
    if split not in SPLITS:
        raise InvalidParameterError(f"split must be one of {SPLITS}, got {split!r}")
    data = Path(data)
    mpath = data / "manifest.json"
    if not mpath.exists():
        raise ModelLoadError(
            f"{data}: no manifest.json (make the data with `compliant-hand teachnet dataset`)"
        )
    manifest = json.loads(mpath.read_text())
    if manifest.get("joints") != list(TEACHNET_JOINTS):
        raise ModelLoadError(
            f"{mpath}: joint order {manifest.get('joints')} differs from {list(TEACHNET_JOINTS)}"
        )
    parts = []
    for key in sorted(manifest["shards"], key=int):
        info = manifest["shards"][key]
        if info["split"] == split and info["frames"] > 0:
            part = load_npz(data / info["file"])
            shard_version = str(part.get("data_version", "teachnet-synth-v2 or older (unversioned shard)"))
            if shard_version != manifest.get("data_version"):
                raise ModelLoadError(
                    f"{data / info['file']}: data version {shard_version} differs from the manifest's "
                    f"{manifest.get('data_version')}: shards of different versions are never mixed"
                )
            parts.append(part)
    if not parts:
        raise ModelLoadError(f"{data}: no frames in split {split!r}")
    keys: tuple[str, ...] = ("human", "robot", "joints", "subject", "keypoints", "camera", "tip_error")
    keys += tuple(k for k in ("pose", "family") if all(k in p for p in parts))
    arrays = {k: np.concatenate([p[k] for p in parts]) for k in keys}
    if max_frames is not None:
        arrays = {k: v[:max_frames] for k, v in arrays.items()}
    arrays["manifest_preprocess"] = np.array(manifest.get("preprocess", ""))
    arrays["manifest_version"] = np.array(manifest.get("data_version", ""))
    return arrays


def export_testset(data: str | Path, out: str | Path, *, per_subject: int = 60) -> Path:
    """A small committed test set: the first ``per_subject`` frames of every test subject."""
    d = load_split(data, "test")
    keep = np.concatenate([np.flatnonzero(d["subject"] == s)[:per_subject] for s in np.unique(d["subject"])])
    arrays = {k: d[k][keep] for k in ("human", "joints", "subject", "keypoints", "camera")}
    arrays["joint_names"] = np.array(TEACHNET_JOINTS)
    arrays["data_version"] = np.array(DATA_VERSION)
    return atomic_save_npz(out, **arrays)
