"""The joint the single-joint faults hit: chosen from the hand's kinematic tree, not its names."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.faults import FAULTS, fault_joint, proximal_flexion_joint
from compliant_hand.hand_model import HandModel
from compliant_hand.scenarios import ALL_TASKS, make_task

SHADOW_TASKS = list(ALL_TASKS)


@pytest.mark.parametrize("name", SHADOW_TASKS)
def test_every_registered_shadow_task_faults_rh_ffj3(name):
    task = make_task(name)
    idx = task.hand.joint_index("rh_FFJ3")
    assert fault_joint(task) == idx
    for fault in ("frozen_joint", "dead_joint"):
        (hook,) = FAULTS[fault].hooks(task)
        assert hook.index == idx and hook.params()["joint"] == "rh_FFJ3"


def test_proximal_flexion_joint_of_each_shadow_finger(shadow):
    hand = shadow.hand
    for tip, joint in [
        ("rh_fftip", "rh_FFJ3"),
        ("rh_mftip", "rh_MFJ3"),
        ("rh_rftip", "rh_RFJ3"),
        ("rh_lftip", "rh_LFJ3"),  # past the metacarpal LFJ5 and the abduction LFJ4
    ]:
        assert hand.joint_names[proximal_flexion_joint(hand, tip)] == joint


def test_allegro_hand_gets_its_index_finger_mcp_flexion(allegro):
    hand = allegro.hand
    names = hand.joint_names

    def chosen(moved):
        mask = np.zeros(hand.nv, dtype=bool)
        mask[[names.index(n) for n in moved]] = True
        return names[fault_joint(SimpleNamespace(hand=hand, perturbed_joints=mask))]

    # a Shadow scenario moves no Allegro finger (its finger labels match no joint): the first finger
    assert chosen([]) == "joint_1.0"
    assert chosen(["joint_0.0", "joint_1.0", "joint_2.0", "joint_3.0"]) == "joint_1.0"
    assert chosen(["joint_4.0", "joint_5.0", "joint_6.0", "joint_7.0"]) == "joint_5.0"


def test_a_hand_without_fingertips_is_a_clear_error(pendulum):
    bare = HandModel.from_pinocchio(pendulum.model, tip_frames=[])
    with pytest.raises(InvalidParameterError, match="fingertip"):
        fault_joint(SimpleNamespace(hand=bare, perturbed_joints=np.ones(bare.nv, dtype=bool)))
