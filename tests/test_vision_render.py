"""Preprocessing (synthetic sphere, computed by hand), bad images, and rendering."""

from __future__ import annotations

import numpy as np
import pytest

from compliant_hand.vision import render as R


def sphere_image(H, W, rc, cc, r, z_edge=0.35, bulge=0.03, dtype=np.float32):
    rr, cc_ = np.mgrid[0:H, 0:W]
    rho2 = (rr - rc) ** 2 + (cc_ - cc) ** 2
    depth = np.zeros((H, W), dtype=dtype)
    inside = rho2 <= r * r
    depth[inside] = z_edge - bulge * np.sqrt(1.0 - rho2[inside] / (r * r))
    return depth, inside


def inner_edge_mean(depth, inside):
    """The reference depth by hand: mean over foreground pixels with a background 4-neighbour."""
    H, W = inside.shape
    vals = []
    for i in range(H):
        for j in range(W):
            if not inside[i, j]:
                continue
            nbrs = [(i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)]
            if any(not (0 <= a < H and 0 <= b < W) or not inside[a, b] for a, b in nbrs):
                vals.append(depth[i, j])
    return float(np.mean(vals))


def test_sphere_crop_matches_hand_computation():
    depth, inside = sphere_image(80, 80, 40, 30, 12)
    out, crop = R.preprocess(depth, return_crop=True)
    # foreground rows 28..52, cols 18..42; +10 px margin -> rows 18..62, cols 8..52: 45 x 45
    assert (crop.r0, crop.c0, crop.side) == (18, 8, 45)
    d0 = inner_edge_mean(depth, inside)
    assert crop.d0 == pytest.approx(d0, abs=1e-6)
    assert out.shape == (100, 100) and out.dtype == np.float32
    assert out.min() == pytest.approx((0.35 - 0.03 - d0) / R.CUBE_HALF, abs=2e-3)  # sphere centre
    assert out.max() == 1.0 and out[0, 0] == 1.0 and out[-1, -1] == 1.0  # background +1
    # the sphere's centre (row 40, col 30) is at the crop centre: crop pixel 22 -> output 49.5
    c = out[45:55, 45:55]
    assert np.all(c < -0.05)
    # symmetric about the centre
    assert np.allclose(out, out[::-1, :], atol=1e-5) and np.allclose(out, out[:, ::-1], atol=1e-5)


def test_crop_near_the_border_is_padded_not_clipped():
    depth, _ = sphere_image(80, 80, 10, 40, 12)
    _, crop = R.preprocess(depth, return_crop=True)
    # rows 0..22 (cut by the image), cols 28..52 -> rows -10..32 (43), cols 18..62 (45)
    assert (crop.r0, crop.c0, crop.side) == (-11, 18, 45)


def test_depth_window_clips_at_125_mm():
    depth, inside = sphere_image(80, 80, 40, 40, 15, bulge=0.2)
    out = R.preprocess(depth)
    assert out.min() == pytest.approx(-1.0)


def test_no_hand_gives_none():
    assert R.preprocess(np.zeros((120, 120), np.float32)) is None
    assert R.preprocess(np.full((120, 120), 2.5, np.float32)) is None  # everything beyond range
    assert R.preprocess(np.full((120, 120), np.nan, np.float32)) is None


def test_nan_pixels_are_missing_not_poison():
    depth, _ = sphere_image(80, 80, 40, 30, 12)
    depth[0:5, :] = np.nan
    depth[40, 30] = np.nan
    depth[60, 60] = np.inf
    out = R.preprocess(depth)
    assert np.all(np.isfinite(out))


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((120, 120), np.uint16),
        np.zeros((120, 120), np.int64),
        np.zeros((120, 120, 3), np.float32),
        np.zeros((8, 8), np.float32),
        [[0.3] * 20] * 20,
    ],
)
def test_wrong_type_shape_dtype_raise(bad):
    with pytest.raises(R.InvalidImageError):
        R.preprocess(bad)


def test_rendered_pair_preprocesses():
    from compliant_hand.hand_model import HandModel
    from compliant_hand.vision import human_hand as hh

    try:
        human = R.HumanRenderer()
        robot = R.RobotRenderer(HandModel.shadow_hand())
    except R.RenderBackendError as exc:
        pytest.skip(str(exc))
    kp = hh.keypoints(hh.HandShape.average(), hh.KEY_POSES["relaxed"])
    dh = human.render(kp, R.Camera())
    dr = robot.render(np.zeros(24), R.Camera())
    for d in (dh, dr):
        assert d.shape == (R.IMAGE_SIZE, R.IMAGE_SIZE) and d.dtype == np.float32
        assert 0.2 < np.median(d[d > 0]) < 0.5
        img = R.preprocess(d)
        assert img.shape == (100, 100) and -1 <= img.min() < 0 and img.max() == 1.0
    noisy = R.add_sensor_noise(dh, np.random.default_rng(0))
    assert np.all(np.isfinite(noisy)) and (noisy == 0).sum() > (dh == 0).sum()
    # a camera pointing away from the hand sees nothing -> no hand
    away = R.Camera(lookat=(0.0, -2.0, 0.3), distance=0.3, azimuth=90.0, elevation=0.0)
    assert R.preprocess(human.render(kp, away)) is None
