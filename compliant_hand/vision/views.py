"""Several robot views per pair, and the training-time image augmentation (data v3).

Rendering (torch-free): :func:`render_pair` draws the human hand (with sensor noise) from
one camera of the operating cone and the retargeted Shadow hand from ``views`` cameras:
view 0 is the human image's camera (the pair the consistency loss compares), views
1..V-1 are further cameras drawn from the same cone (TeachNet rendered each human frame's
robot pose from 9 fixed views; here they are random, a different set per frame).

Augmentation (torch, training only): :func:`augment_pairs` applies one random in-plane
rotation (±``ROTATE_DEG``), scale (``SCALE``) and shift (±``SHIFT_PX``) per sample to the
human image and to the robot image it is paired with (the same warp, so the consistency
pair keeps its geometry), then to the human image only a depth offset and a depth-range
scale of the hand pixels. Background stays +1 (warped as ``x - 1`` with zero padding).
"""

from __future__ import annotations

import numpy as np

ROTATE_DEG = 30.0
SCALE = (0.9, 1.1)
SHIFT_PX = 4
DEPTH_OFFSET = 0.15  # half range, in normalised depth units (x 0.125 m)
DEPTH_SCALE = (0.85, 1.15)
AUGMENT_VERSION = "rot30/scale0.9-1.1/shift4/depth-offset0.15/depth-scale0.85-1.15/v3"


def render_pair(state: dict, kp: np.ndarray, q: np.ndarray, rng: np.random.Generator, views: int):
    """(human uint8 (100,100), robot uint8 (views,100,100), cameras (views,6)) or None (no hand)."""
    from compliant_hand.vision import render as R

    cams = [R.sample_camera(rng) for _ in range(views)]
    h = R.preprocess(R.add_sensor_noise(state["human"].render(kp, cams[0]), rng))
    if h is None:
        return None
    robot = []
    for cam in cams:
        r = R.preprocess(state["robot"].render(q, cam))
        if r is None:
            return None
        robot.append(R.to_uint8(r))
    return R.to_uint8(h), np.stack(robot), np.stack([c.as_array() for c in cams])


def pick_views(n: int, views: int, gen, p_same: float = 0.5):
    """Robot view index per sample: view 0 (the human's camera) with probability ``p_same``."""
    import torch

    if views <= 1:
        return torch.zeros(n, dtype=torch.long)
    other = torch.randint(1, views, (n,), generator=gen)
    same = torch.rand(n, generator=gen) < p_same
    return torch.where(same, torch.zeros_like(other), other)


def augment_pairs(human, robot, gen):
    """Warp (rotation, scale, shift) both images per sample; depth offset/scale on the human one."""
    import math

    import torch
    import torch.nn.functional as F

    B = human.shape[0]
    ang = (torch.rand(B, generator=gen) * 2 - 1) * math.radians(ROTATE_DEG)
    scale = SCALE[0] + torch.rand(B, generator=gen) * (SCALE[1] - SCALE[0])
    size = human.shape[-1]
    shift = (torch.randint(-SHIFT_PX, SHIFT_PX + 1, (B, 2), generator=gen).float()) * (2.0 / size)
    cos, sin = torch.cos(ang) / scale, torch.sin(ang) / scale
    theta = torch.stack(
        [torch.stack([cos, -sin, shift[:, 0]], 1), torch.stack([sin, cos, shift[:, 1]], 1)], 1
    )
    grid = F.affine_grid(theta, list(human.shape), align_corners=False)

    def warp(x):
        return F.grid_sample(x - 1.0, grid, mode="bilinear", padding_mode="zeros", align_corners=False) + 1.0

    human, robot = warp(human), warp(robot)
    hand = human < 0.999
    off = (torch.rand(B, 1, 1, 1, generator=gen) * 2 - 1) * DEPTH_OFFSET
    dscale = DEPTH_SCALE[0] + torch.rand(B, 1, 1, 1, generator=gen) * (DEPTH_SCALE[1] - DEPTH_SCALE[0])
    human = torch.where(hand, (human * dscale + off).clamp(-1, 1), human)
    return human, robot
