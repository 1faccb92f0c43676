"""TeachNetTargetSource: camera-rate holding, HandModel joint order, no-hand -> None."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("torch")

from compliant_hand.exceptions import InvalidStateError  # noqa: E402
from compliant_hand.hand_model import HandModel  # noqa: E402
from compliant_hand.vision import TEACHNET_JOINTS  # noqa: E402
from compliant_hand.vision import human_hand as hh  # noqa: E402
from compliant_hand.vision.teachnet import SHIPPED  # noqa: E402

pytestmark = pytest.mark.skipif(not SHIPPED.exists(), reason="shipped checkpoint not present")


@pytest.fixture(scope="module")
def source():
    from compliant_hand.targets.teachnet import TeachNetTargetSource
    from compliant_hand.vision.render import RenderBackendError

    hand = HandModel.shadow_hand()
    src = TeachNetTargetSource(hand=hand)
    try:
        src.target(hh.KEY_POSES["open"], 0.0)
    except RenderBackendError as exc:
        pytest.skip(str(exc))
    return src


def test_output_in_hand_model_order_with_wrist_held(source):
    source.reset()
    q = source.target(hh.KEY_POSES["fist"], 0.0)
    hand = source.hand
    assert q.shape == (hand.nq,) and np.all(np.isfinite(q))
    for name in ("rh_WRJ2", "rh_WRJ1"):
        assert q[hand.joint_index(name)] == 0.0
    with __import__("torch").no_grad():
        q22 = source.net(__import__("torch").from_numpy(source.last_image)[None, None]).numpy()[0]
    for i, name in enumerate(TEACHNET_JOINTS):
        assert q[hand.joint_index(name)] == pytest.approx(q22[i])
    # a fist flexes the fingers more than an open hand
    q_open = source.target(hh.KEY_POSES["open"], 1.0)
    flex = [hand.joint_index(n) for n in ("rh_FFJ3", "rh_MFJ3", "rh_RFJ3")]
    assert q[flex].mean() > q_open[flex].mean() + 0.3


def test_held_between_camera_frames(source):
    source.reset()
    a = source.target(hh.KEY_POSES["open"], 0.0)
    b = source.target(hh.KEY_POSES["fist"], 0.02)  # before the next 30 Hz tick: held
    assert np.array_equal(a, b) and source.frames == 1
    c = source.target(hh.KEY_POSES["fist"], 1.0 / 30.0)
    assert source.frames == 2 and not np.array_equal(a, c)
    with pytest.raises(InvalidStateError, match="backwards"):
        source.target(hh.KEY_POSES["fist"], 0.0)


def test_no_hand_is_none_and_bad_input_raises(source):
    from compliant_hand.vision.render import Camera

    source.reset()
    assert source.target_from_depth(np.zeros((160, 160), np.float32)) is None
    assert source.target_from_depth(np.full((160, 160), np.nan)) is None
    assert source.no_hand == 2
    with pytest.raises(Exception, match="dtype"):
        source.target_from_depth(np.zeros((160, 160), np.uint16))
    with pytest.raises(InvalidStateError):
        source.target(np.zeros(7), 0.0)
    with pytest.raises(InvalidStateError):
        source.target(np.full(20, np.nan), 0.0)
    cam = source.camera
    try:
        source.camera = Camera(lookat=(0.0, -2.0, 0.3), distance=0.3)
        source.reset()
        assert source.target(hh.KEY_POSES["open"], 0.0) is None  # hand out of view
        assert source.target(hh.KEY_POSES["open"], 0.01) is None  # held "no hand"
    finally:
        source.camera = cam
    # keypoints work as input too
    kp = hh.keypoints(hh.HandShape.average(), hh.KEY_POSES["open"])
    source.reset()
    assert source.target(kp, 0.0).shape == (24,)
