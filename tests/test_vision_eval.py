"""``teachnet eval``: TeachNet's curves (PNG + JSON), the task-pose set, and its bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")

from compliant_hand.cli import main  # noqa: E402
from compliant_hand.io import atomic_save_npz, load_npz  # noqa: E402
from compliant_hand.vision.task_poses import TASK_POSE_VERSION  # noqa: E402
from compliant_hand.vision.teachnet import SHIPPED  # noqa: E402

TESTSET = Path(__file__).resolve().parent / "data" / "teachnet_testset.npz"
pytestmark = pytest.mark.skipif(not SHIPPED.exists(), reason="shipped checkpoint not present")


def _one_line_error(capsys, argv, needle):
    rc = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error: ") and needle in err[0], err


@pytest.fixture
def task_pose_file(tmp_path):
    """A small task-pose set made of committed test frames (the arrays of a real one)."""
    d = load_npz(TESTSET)
    n = 24
    q = d["joints"][:n]
    path = tmp_path / "tp.npz"
    atomic_save_npz(
        path,
        human=d["human"][:n],
        joints=q,
        task_joints=q + 0.05,
        pose=np.zeros((n, 20), np.float32),
        subject=d["subject"][:n],
        camera=d["camera"][:n],
        task=np.array(["grasp_a"] * 12 + ["grasp_b"] * 12),
        keypose=np.zeros(n, np.int32),
        collides=np.zeros(n, bool),
        version=np.array(TASK_POSE_VERSION),
        skipped=np.array("{}"),
    )
    return path


def test_eval_writes_curves_and_task_poses(tmp_path, capsys, task_pose_file):
    out = tmp_path / "e.json"
    rc = main(
        ["teachnet", "eval", "--data", str(TESTSET), "--task-poses", str(task_pose_file), "--json", str(out)]
    )
    assert rc == 0
    r = json.loads(out.read_text())
    m = r["model"]
    assert set(m["acc"]) >= {"0.1", "0.15", "0.2", "0.25", "0.3"}
    assert len(m["curves"]["max_error"]) == len(m["curves"]["thresholds"]) == 41
    assert m["curves"]["thresholds"][-1] == 0.4 and len(m["per_joint_mae"]) == 22
    tp = r["task_poses"]["model"]
    assert r["task_poses"]["frames"] == 24 and set(tp["per_task"]) == {"grasp_a", "grasp_b"}
    assert tp["vs_demonstrator"]["mean"] != tp["mean"]
    for name in (
        "e_max_error",
        "e_mean_error",
        "e_per_joint",
        "e_task_poses_max_error",
        "e_task_poses_per_joint",
    ):
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    assert "task poses: mean" in capsys.readouterr().out


def test_eval_task_poses_bad_input(tmp_path, capsys):
    _one_line_error(capsys, ["teachnet", "eval", "--json", str(tmp_path / "x.json")], "--task-poses")
    _one_line_error(capsys, ["teachnet", "eval", "--task-poses", str(TESTSET)], "not a task-pose set")
    _one_line_error(capsys, ["teachnet", "eval", "--task-poses", str(tmp_path)], "is a folder")
    bad = tmp_path / "bad.npz"
    bad.write_text("not an archive")
    _one_line_error(capsys, ["teachnet", "eval", "--task-poses", str(bad)], "not an .npz")


def test_task_pose_set_is_built_from_the_tasks_key_poses(tmp_path):
    from compliant_hand.targets.keypoints import task_human_poses
    from compliant_hand.vision import TEACHNET_JOINTS
    from compliant_hand.vision.task_poses import load_or_build

    calls = []

    def key_poses():
        calls.append(1)
        return task_human_poses(["grasp_ball", "no_such_task"])

    path = tmp_path / "tp.npz"
    d = load_or_build(path, key_poses, subjects=2, cameras=1)
    shadow, _, hand = task_human_poses(["grasp_ball"])[0]["grasp_ball"]
    assert len(d["human"]) == 2 * len(shadow) and d["human"].dtype == np.uint8
    assert set(d["subject"].tolist()) == {0, 10}  # held-out (test-split) subjects
    idx = [hand.joint_index(n) for n in TEACHNET_JOINTS]
    np.testing.assert_allclose(d["task_joints"][0], shadow[0][idx], atol=1e-6)  # the demonstrator's
    assert "no_such_task" in json.loads(str(d["skipped"]))
    again = load_or_build(path, key_poses)  # cached: not rebuilt
    assert len(calls) == 1 and np.array_equal(again["human"], d["human"])
