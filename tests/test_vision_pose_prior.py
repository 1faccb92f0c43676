"""Pose prior v3: families within the anatomical limits, and no training pose copied from a task."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from compliant_hand.vision import human_hand as hh
from compliant_hand.vision.pose_prior import EXCLUSION_RAD, FAMILIES, min_distance, sample_pose_v3

DATA = Path(__file__).resolve().parents[1] / "data" / "teachnet_v3"
GRASPS = ("grasp_cube", "grasp_cylinder", "grasp_can", "grasp_ball")


def test_every_family_is_drawn_and_stays_in_the_limits():
    rng = np.random.default_rng(0)
    draws = [sample_pose_v3(rng) for _ in range(3000)]
    poses = np.array([p for p, _ in draws])
    fams = [f for _, f in draws]
    assert set(fams) == set(FAMILIES)
    assert np.all(poses >= hh.POSE_LOWER - 1e-12) and np.all(poses <= hh.POSE_UPPER + 1e-12)
    tf = np.array([p for p, f in draws if f == "three_finger"])
    # three-finger grasps: middle and ring stay near extended, index and little flex
    mid_ring = tf[:, [5, 6, 9, 10]]
    idx_pinky = tf[:, [1, 2, 13, 14]]
    assert np.percentile(mid_ring, 90) < np.deg2rad(25) < np.percentile(idx_pinky, 60)
    # variations: aperture and abduction spread
    assert np.ptp(tf[:, 2]) > np.deg2rad(60) and np.ptp(tf[:, 0]) > np.deg2rad(30)


@pytest.fixture(scope="module")
def task_human_poses():
    pytest.importorskip("torch")
    from compliant_hand.targets.keypoints import task_human_poses

    poses, skipped = task_human_poses()
    missing = [t for t in GRASPS if t not in poses]
    assert not missing, f"grasp tasks did not load: {[skipped.get(t) for t in missing]}"
    return np.concatenate([h for _, h, _ in poses.values()])


def test_no_prior_sample_is_a_copy_of_a_task_key_pose(task_human_poses):
    """The task key poses (converted with human_pose_from_shadow) are a test of generalisation."""
    rng = np.random.default_rng(0)  # the dataset's seed
    poses = np.array([sample_pose_v3(rng)[0] for _ in range(20000)])
    d = min_distance(poses, task_human_poses)
    assert d.min() > EXCLUSION_RAD, d.min()  # measured 0.20 rad (max |angle difference|)


@pytest.mark.skipif(not (DATA / "manifest.json").exists(), reason="data/teachnet_v3 not generated here")
def test_no_generated_training_pose_is_a_copy_of_a_task_key_pose(task_human_poses):
    from compliant_hand.io import load_npz

    manifest = json.loads((DATA / "manifest.json").read_text())
    train = [v for v in manifest["shards"].values() if v["split"] == "train"][:40]
    if not train:
        pytest.skip("no training shard yet")
    poses = np.concatenate([load_npz(DATA / v["file"])["pose"] for v in train])
    assert min_distance(poses, task_human_poses).min() > EXCLUSION_RAD
