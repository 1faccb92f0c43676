"""The rendered ``teachnet`` target source (demonstrator -> human hand -> depth -> TeachNet)."""

import numpy as np
import pytest

pytest.importorskip("torch")

from compliant_hand.scenarios import make_task  # noqa: E402
from compliant_hand.targets import make_source  # noqa: E402
from compliant_hand.targets.keypoints import _calibrate, human_pose_from_shadow  # noqa: E402
from compliant_hand.targets.teachnet import RenderedTeachNetSource  # noqa: E402


@pytest.fixture(scope="module")
def task():
    return make_task("grasp_ball")


def test_calibration_pairs_joints_by_anatomy(task):
    from compliant_hand.vision import human_hand as hh

    _, _, joints, gains = _calibrate(task.hand)
    names = [task.hand.joint_names[j] for j in joints]
    assert names[hh.POSE_NAMES.index("index_mcp")] == "rh_FFJ3"
    assert names[hh.POSE_NAMES.index("pinky_dip")] == "rh_LFJ1"
    assert len(set(names)) == hh.N_POSE  # one Shadow joint per human angle
    # flexing a human joint flexes the matching Shadow joint
    for finger in ("index", "middle", "ring", "pinky"):
        for part in ("mcp", "pip", "dip"):
            assert gains[hh.POSE_NAMES.index(f"{finger}_{part}")] > 0


def test_human_pose_roundtrip_through_retargeting(task):
    from compliant_hand.vision import human_hand as hh
    from compliant_hand.vision.retarget import Retargeter

    retargeter = Retargeter(task.hand)
    fingers = [i for i, n in enumerate(task.hand.joint_names) if "WRJ" not in n]
    q = task.reference.poses[-1]
    pose = human_pose_from_shadow(task.hand, q, refine=4, retargeter=retargeter)
    assert ((pose >= hh.POSE_LOWER - 1e-12) & (pose <= hh.POSE_UPPER + 1e-12)).all()
    q_back = retargeter.retarget(hh.keypoints(hh.HandShape.average(), pose)).q
    assert np.abs(q_back - q)[fingers].mean() < 0.15  # measured 0.10 rad on this pose


def test_source_holds_frames_at_camera_rate_and_the_wrist(task):
    src = make_source("teachnet", task, seed=0)
    assert isinstance(src, RenderedTeachNetSource)
    lat = src.source.latency_s
    assert 0.0 < lat < 1.0 / 30.0  # the measured vision latency, from the sidecar
    src.reset()
    assert src(0.0) is None  # frame 0 is captured at t=0 but not ready before its latency
    a, b = src(lat + 1e-4), src(0.02)
    assert a.shape == (task.hand.nv,) and np.isfinite(a).all()
    np.testing.assert_array_equal(a, b)  # held between camera frames
    c0 = src(1.0 / 30.0 + 1e-6)  # frame 1 captured, frame 0 still the target
    np.testing.assert_array_equal(a, c0)
    c = src(1.0 / 30.0 + lat + 1e-4)
    assert src.source.frames == 2
    wrist = [i for i, n in enumerate(task.hand.joint_names) if "WRJ" in n]
    np.testing.assert_array_equal(c[wrist], task.q0[wrist])


def _targets(task, seed, times):
    """The source's targets at ``times``, driven at 1 kHz as the loop does (camera at 30 Hz)."""
    src = make_source("teachnet", task, seed=seed)
    src.reset()
    out, want = [], list(times)
    for t in np.arange(0.0, max(times) + 1e-9, 0.001):
        q = src(t)
        if want and t >= want[0] - 1e-9:
            out.append(q)
            want.pop(0)
    return src, np.array(out)


def test_trials_vary_with_the_seed_and_repeat_with_it(task):
    times = np.round(np.arange(0.05, 2.0, 0.2), 3)
    a_src, a = _targets(task, 0, times)
    _, a2 = _targets(task, 0, times)
    b_src, b = _targets(task, 1, times)
    assert np.isfinite(a).all() and np.isfinite(b).all()
    np.testing.assert_array_equal(a, a2)  # same seed: same subject, camera, noise -> same targets
    assert np.abs(a - b).max() > 1e-3  # another seed: another trial
    pa, pb = a_src.params(), b_src.params()
    assert (pa["subject"], pa["camera"], pa["noise_seed"]) != (pb["subject"], pb["camera"], pb["noise_seed"])
    assert pa["subject"] % 10 == 0  # a held-out (test-split) subject
    cam = np.array(pa["camera"])
    from compliant_hand.vision.render import Camera

    base = Camera().as_array()
    assert np.all(np.abs(cam[:3] - base[:3]) <= 0.02 + 1e-6) and abs(cam[3] - base[3]) <= 0.02 + 1e-6
    assert abs(cam[4] - base[4]) <= 5 + 1e-4 and abs(cam[5] - base[5]) <= 5 + 1e-4
    # reset() restarts the trial: the same targets again
    a_src.reset()
    _, a3 = _targets(task, 0, times)
    np.testing.assert_array_equal(a3, a)


def test_a_frame_without_a_hand_is_a_missing_frame(task, monkeypatch):
    src = make_source("teachnet", task, seed=0)
    src.reset()
    monkeypatch.setattr(src.source, "_infer", lambda image: None)  # no hand in the image
    assert src(0.0) is None  # never a NaN target
