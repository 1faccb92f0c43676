"""The task-pose test set: the tasks' key poses, rendered from held-out subjects and cameras.

For every task that loads (``compliant_hand.scenarios.make_task(name)``) each distinct key
pose of its demonstrator reference (``task.reference.poses``, Shadow joint angles) is
turned into the human pose a demonstrator would show
(:func:`~compliant_hand.targets.keypoints.task_human_poses`, i.e. ``human_pose_from_shadow``
with 4 refinement steps; computed on the targets floor and passed in), posed on
``subjects`` held-out hand shapes (the dataset's *test* subjects: id % 10 == 0, shape =
``HandShape.sample(default_rng([data_seed, id]))``, exactly as the dataset draws them)
and rendered with sensor noise from ``cameras`` camera poses of the operating cone
drawn from a stream that the dataset never uses. Labels:

* ``joints`` — the retargeted Shadow pose of that subject's keypoints (the dataset's
  labelling, so the numbers compare with the held-out-subject split);
* ``task_joints`` — the task's own key pose (the demonstrator's Shadow pose).

Torch-free; tasks that do not load are listed in ``skipped`` (with the reason).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from compliant_hand.vision import TEACHNET_JOINTS

TASK_POSE_VERSION = "teachnet-task-poses-v1"
CAMERA_STREAM = 7_771_001  # rng stream of the held-out cameras (never used by the dataset)
DEFAULT_SUBJECTS = 8
DEFAULT_CAMERAS = 2
_FINGER_COLUMNS = {
    f: [i for i, n in enumerate(TEACHNET_JOINTS) if n.startswith(f"rh_{f}")]
    for f in ("FF", "MF", "RF", "LF", "TH")
}


def build(
    keyposes: dict,
    skipped: dict | None = None,
    *,
    subjects: int = DEFAULT_SUBJECTS,
    cameras: int = DEFAULT_CAMERAS,
    data_seed: int = 0,
) -> dict:
    """The task-pose set as arrays (see the module doc) plus ``skipped`` (JSON string).

    ``keyposes``: task name -> (Shadow key poses (K, nv), human poses (K, 20), HandModel), as
    :func:`compliant_hand.targets.keypoints.task_human_poses` returns them (with ``skipped``).
    """
    import json

    from compliant_hand.vision import human_hand as hh
    from compliant_hand.vision import render as R
    from compliant_hand.vision.retarget import Retargeter

    skipped = dict(skipped or {})
    if not keyposes:
        raise RuntimeError(f"no task could be loaded for the task-pose set: {skipped}")
    hand = next(iter(keyposes.values()))[2]
    idx = [hand.joint_index(n) for n in TEACHNET_JOINTS]
    retargeter = Retargeter(hand)
    renderer = R.HumanRenderer()
    test_ids = [10 * i for i in range(subjects)]
    shapes = {s: hh.HandShape.sample(np.random.default_rng([data_seed, s])) for s in test_ids}
    rows: dict[str, list] = {
        k: []
        for k in (
            "human",
            "joints",
            "task_joints",
            "pose",
            "subject",
            "camera",
            "task",
            "keypose",
            "collides",
        )
    }
    for ti, (name, (shadow, human, _)) in enumerate(keyposes.items()):
        for k, (q, pose) in enumerate(zip(shadow, human, strict=True)):
            for s in test_ids:
                renderer.set_shape(shapes[s])
                kp = hh.keypoints(shapes[s], pose)
                res = retargeter.retarget(kp)
                for c in range(cameras):
                    rng = np.random.default_rng([CAMERA_STREAM, ti, k, s, c])
                    cam = R.sample_camera(rng)
                    img = R.preprocess(R.add_sensor_noise(renderer.render(kp, cam), rng))
                    if img is None:
                        continue
                    rows["human"].append(R.to_uint8(img))
                    rows["joints"].append(res.q22.astype(np.float32))
                    rows["task_joints"].append(q[idx].astype(np.float32))
                    rows["pose"].append(pose.astype(np.float32))
                    rows["subject"].append(s)
                    rows["camera"].append(cam.as_array())
                    rows["task"].append(name)
                    rows["keypose"].append(k)
                    rows["collides"].append(bool(res.collides))
    arrays = {k: np.array(v) for k, v in rows.items()}
    arrays["human"] = arrays["human"].astype(np.uint8)
    arrays["subject"] = arrays["subject"].astype(np.int32)
    arrays["keypose"] = arrays["keypose"].astype(np.int32)
    arrays["version"] = np.array(TASK_POSE_VERSION)
    arrays["skipped"] = np.array(json.dumps(skipped))
    arrays["joint_names"] = np.array(TEACHNET_JOINTS)
    return arrays


def load_or_build(path: str | Path, key_poses, **kwargs) -> dict:
    """Load the task-pose set from ``path`` if it exists (checked), else build and write it.

    ``key_poses()`` -> ``(keyposes, skipped)`` is called only to build (e.g.
    :func:`compliant_hand.targets.keypoints.task_human_poses`).
    """
    from compliant_hand.exceptions import ModelLoadError
    from compliant_hand.io import atomic_save_npz, load_npz

    path = Path(path)
    if path.exists():
        d = load_npz(path)
        if str(d.get("version", "")) != TASK_POSE_VERSION or "task_joints" not in d:
            raise ModelLoadError(f"{path} is not a task-pose set ({TASK_POSE_VERSION}); delete it to rebuild")
        return d
    d = build(*key_poses(), **kwargs)
    atomic_save_npz(path, **d)  # type: ignore[arg-type]
    return d


def per_task(pred: np.ndarray, d: dict) -> dict:
    """Mean |error| per task against ``joints`` and against the demonstrator's ``task_joints``."""
    out = {}
    for name in dict.fromkeys(d["task"].tolist()):
        m = d["task"] == name
        out[name] = {
            "frames": int(m.sum()),
            "mean": round(float(np.abs(pred[m] - d["joints"][m]).mean()), 5),
            "mean_vs_demonstrator": round(float(np.abs(pred[m] - d["task_joints"][m]).mean()), 5),
            "per_finger_vs_demonstrator": {
                f: round(float(np.abs(pred[m][:, cols] - d["task_joints"][m][:, cols]).mean()), 5)
                for f, cols in _FINGER_COLUMNS.items()
            },
            # signed mean (prediction - demonstrator) per joint: which way the targets are off
            "signed_vs_demonstrator": {
                j: round(float(v), 4)
                for j, v in zip(TEACHNET_JOINTS, (pred[m] - d["task_joints"][m]).mean(axis=0), strict=True)
            },
        }
    return out
