"""Retargeting: the Shadow's own keypoints give back the Shadow pose; keypoint input checks."""

from __future__ import annotations

import numpy as np
import pytest

from compliant_hand.exceptions import InvalidStateError
from compliant_hand.hand_model import HandModel
from compliant_hand.vision import TEACHNET_JOINTS
from compliant_hand.vision import human_hand as hh
from compliant_hand.vision.retarget import Retargeter


@pytest.fixture(scope="module")
def rt():
    return Retargeter(HandModel.shadow_hand())


def test_teachnet_joint_names_exist_in_hand_model(rt):
    names = rt.hand.joint_names
    assert len(TEACHNET_JOINTS) == 22 and len(set(TEACHNET_JOINTS)) == 22
    assert all(n in names for n in TEACHNET_JOINTS)
    assert not any("WRJ" in n for n in TEACHNET_JOINTS)
    # mapped by name (the 22 happen to be HandModel's order minus the wrist, but nothing relies on it)
    assert [names[i] for i in rt.active] == list(TEACHNET_JOINTS)


def test_recovers_shadow_pose_from_shadow_keypoints(rt):
    rng = np.random.default_rng(7)
    worst = []
    for _ in range(12):
        q22 = rng.uniform(rt.lower, rt.upper) * 0.8 + 0.1 * (rt.lower + rt.upper)
        q = rt.full_q(q22)
        res = rt.retarget(rt.shadow_keypoints(q))
        worst.append(np.abs(res.q - q).max())
        assert np.all(res.q[rt.wrist_idx] == 0.0)
    assert max(worst) <= 0.02, worst


def test_recovery_is_frame_invariant(rt):
    """Keypoints given in another (rotated, shifted) frame map to the same pose."""
    q = rt.full_q(np.clip(np.full(22, 0.4), rt.lower, rt.upper))
    kp = rt.shadow_keypoints(q)
    a = 0.7
    Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
    res = rt.retarget(kp @ Rz.T + np.array([0.1, -0.3, 0.5]))
    assert np.abs(res.q - q).max() <= 0.02


def test_human_keypoints_within_limits(rt):
    rng = np.random.default_rng(3)
    shape = hh.HandShape.sample(rng)
    for _ in range(3):
        res = rt.retarget(hh.keypoints(shape, hh.sample_pose(rng)))
        assert np.all(res.q22 >= rt.lower - 1e-12) and np.all(res.q22 <= rt.upper + 1e-12)
        assert res.tip_error < 0.03


def test_bad_keypoints_raise(rt):
    with pytest.raises(InvalidStateError):
        rt.retarget(np.zeros((20, 3)))
    kp = rt.shadow_keypoints(np.zeros(24))
    kp[5, 1] = np.nan
    with pytest.raises(InvalidStateError):
        rt.retarget(kp)
