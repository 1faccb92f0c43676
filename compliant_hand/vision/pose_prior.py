"""Pose prior v3: grasp families written from hand anatomy / grasp taxonomy, plus the general prior.

Torch-free. :func:`sample_pose_v3` draws one 20-value human pose (see
:mod:`compliant_hand.vision.human_hand` for the layout) from a mixture of

* ``three_finger`` — thumb, index and little finger close on an object (a tripod-like
  precision/intermediate grasp of the Feix et al. taxonomy with the middle and ring fingers
  held extended, as a teleoperator does for a TH/FF/LF task);
* ``power`` — a cylindrical / spherical power grasp; the object diameter (30–100 mm)
  sets the aperture (smaller object, more flexion);
* ``hook`` — MCPs nearly straight, PIP/DIP flexed, thumb relaxed or extended;
* ``press`` — a flat hand, all five digits nearly extended (pushing with the palm or the
  finger pads);
* ``sweep`` — a flat hand swept sideways: all four fingers abducted together, MCP
  flexion graded across the fingers;
* ``general`` — the v2 prior (:func:`~compliant_hand.vision.human_hand.sample_pose`).

Every family has its variations: aperture / object size, abduction, and per-finger
*timing*: a grasp is a closing motion with progress ``s`` in [0, 1] from a pre-shape to
the closed pose, and each digit runs ahead of or behind the others (the thumb often
first), so the prior also covers the approach frames between open and closed.

Nothing here is read from the task files (``tasks/*.yaml``) or their key poses: the
ranges below are anatomical (joint ranges of motion, typical grasp apertures), so the
tasks' key poses stay a test of generalisation. ``tests/test_vision_pose_prior.py``
checks that no sample comes within :data:`EXCLUSION_RAD` (max over the 20 angles) of any
task key pose converted to a human pose.
"""

from __future__ import annotations

import numpy as np

from compliant_hand.vision import human_hand as hh

_D = np.deg2rad
FAMILIES = ("three_finger", "power", "hook", "press", "sweep", "general")
WEIGHTS = (0.24, 0.22, 0.10, 0.08, 0.08, 0.28)
#: max-abs-angle distance [rad] within which a training pose would count as a copy of a task pose
EXCLUSION_RAD = 0.05
PRIOR_VERSION = "pose-prior-v3.2"

_IDX, _MID, _RING, _PINKY = 0, 1, 2, 3


def _finger(pose: np.ndarray, i: int, abd: float, mcp: float, pip: float, dip: float) -> None:
    pose[4 * i : 4 * i + 4] = [abd, mcp, pip, dip]


def _thumb(pose: np.ndarray, cmc_abd: float, cmc_flex: float, mcp: float, ip: float) -> None:
    pose[16:20] = [cmc_abd, cmc_flex, mcp, ip]


def _progress(rng: np.random.Generator, s: float, lead: float = 0.0) -> float:
    """One digit's closing progress: the grasp's ``s`` shifted by a per-digit timing offset."""
    return float(np.clip(s + lead + rng.normal(0.0, 0.12), 0.0, 1.0))


def _dip(rng: np.random.Generator, pip: float) -> float:
    """DIP follows PIP (the shared flexor tendon); the ratio varies ~0.45-1 between people and grasps."""
    return rng.uniform(0.45, 1.0) * pip + rng.normal(0.0, _D(5))


def _extended(rng: np.random.Generator, pose: np.ndarray, i: int) -> None:
    """A finger held out of the grasp: nearly straight, slight natural flexion."""
    mcp = rng.uniform(_D(-2), _D(22))
    pip = rng.uniform(_D(0), _D(25))
    _finger(pose, i, rng.normal(0.0, _D(5)), mcp, pip, _dip(rng, pip))


def _grasp_s(rng: np.random.Generator) -> float:
    """Closing progress of a grasp: mostly closed frames, some of the approach."""
    return float(rng.uniform(0.0, 1.0) ** 0.6)


def _closure(rng: np.random.Generator, si: float, small_object: float) -> tuple[float, float]:
    """(MCP, PIP) flexion of a closing finger.

    The closure pattern varies from MCP-led (flex at the knuckle, PIP follows) to
    PIP-led (knuckle nearly straight, the finger curls at PIP/DIP: a hook-like pinch),
    over the anatomical ranges.
    """
    rho = rng.uniform()  # 0: PIP-led .. 1: MCP-led
    mcp = si * rho * rng.uniform(_D(20), _D(85))
    pip = si * rng.uniform(_D(15), _D(60) + _D(50) * max(small_object, 1.0 - rho))
    return mcp, pip


def three_finger(rng: np.random.Generator) -> np.ndarray:
    """Thumb + index + little finger close on an object; middle and ring extended."""
    pose = np.zeros(hh.N_POSE)
    s = _grasp_s(rng)
    small = rng.uniform(0.0, 1.0)  # object size: 1 small (more flexion) .. 0 large
    for i in (_IDX, _PINKY):
        si = _progress(rng, s, rng.normal(0.0, 0.1))
        mcp, pip = _closure(rng, si, small)
        # index and little finger reach past the extended middle/ring fingers: spread
        # out or tucked in, over the whole abduction range
        abd = rng.uniform(_D(-22), _D(22))
        _finger(pose, i, abd, mcp, pip, _dip(rng, pip))
    for i in (_MID, _RING):
        _extended(rng, pose, i)
    st = _progress(rng, s, rng.uniform(0.0, 0.3))  # the thumb often leads
    _thumb(
        pose,
        rng.uniform(_D(0), _D(60)),
        rng.uniform(_D(-10), _D(15)) + st * rng.uniform(_D(0), _D(45)),
        st * rng.uniform(_D(0), _D(62)),
        st * rng.uniform(_D(-5), _D(82)),
    )
    return pose


def power(rng: np.random.Generator) -> np.ndarray:
    """A cylindrical / spherical power grasp; object diameter 30-100 mm sets the aperture."""
    pose = np.zeros(hh.N_POSE)
    s = _grasp_s(rng)
    diameter = rng.uniform(0.03, 0.10)
    c = (0.10 - diameter) / 0.07  # closure: 0 (100 mm) .. 1 (30 mm)
    spherical = rng.uniform()  # 0 cylinder (fingers parallel) .. 1 sphere (fingers fanned)
    for i in range(4):
        si = _progress(rng, s, rng.normal(0.0, 0.08))
        mcp = si * (_D(25) + c * _D(45) + rng.normal(0.0, _D(7)))
        pip = si * (_D(30) + c * _D(55) + rng.normal(0.0, _D(8)))
        fan = (_D(8), _D(0), _D(-6), _D(-12))[i] * spherical
        _finger(pose, i, fan + rng.normal(0.0, _D(4)), mcp, pip, _dip(rng, pip))
    st = _progress(rng, s, rng.uniform(-0.1, 0.3))
    _thumb(
        pose,
        rng.uniform(_D(25), _D(60)),
        rng.uniform(_D(-5), _D(15)) + st * (_D(10) + c * _D(30)),
        st * (_D(5) + c * _D(35) + rng.normal(0.0, _D(6))),
        st * (_D(5) + c * _D(45) + rng.normal(0.0, _D(8))),
    )
    return pose


def hook(rng: np.random.Generator) -> np.ndarray:
    """Hook grasp (a handle): MCPs near straight, PIP and DIP flexed, thumb out of the way."""
    pose = np.zeros(hh.N_POSE)
    s = _grasp_s(rng)
    for i in range(4):
        si = _progress(rng, s, rng.normal(0.0, 0.08))
        pip = si * rng.uniform(_D(45), _D(105))
        dip = si * rng.uniform(_D(25), _D(75))
        _finger(pose, i, rng.normal(0.0, _D(5)), rng.uniform(_D(-2), _D(28)), pip, dip)
    _thumb(
        pose,
        rng.uniform(_D(-5), _D(45)),
        rng.uniform(_D(-15), _D(25)),
        rng.uniform(_D(0), _D(30)),
        rng.uniform(_D(-5), _D(35)),
    )
    return pose


def press(rng: np.random.Generator) -> np.ndarray:
    """Five-finger press: a flat hand, digits nearly extended, slight shared MCP flexion."""
    pose = np.zeros(hh.N_POSE)
    mcp0 = rng.uniform(_D(0), _D(35))
    spread = rng.uniform(-0.2, 1.0)
    for i in range(4):
        pip = rng.uniform(_D(0), _D(30))
        fan = (_D(8), _D(0), _D(-6), _D(-12))[i] * spread
        mcp = mcp0 + rng.normal(0.0, _D(7))
        _finger(pose, i, fan + rng.normal(0.0, _D(3)), mcp, pip, _dip(rng, pip))
    _thumb(
        pose,
        rng.uniform(_D(5), _D(55)),
        rng.uniform(_D(-15), _D(30)),
        rng.uniform(_D(0), _D(35)),
        rng.uniform(_D(-5), _D(35)),
    )
    return pose


def sweep(rng: np.random.Generator) -> np.ndarray:
    """Sweep: a flat hand swept sideways, all fingers abducted together, graded MCP flexion."""
    pose = np.zeros(hh.N_POSE)
    side = rng.uniform(_D(-18), _D(18))
    grade = rng.uniform(_D(-20), _D(20))  # MCP flexion changing from index to little finger
    mcp0 = rng.uniform(_D(0), _D(40))
    for i in range(4):
        pip = rng.uniform(_D(0), _D(35))
        mcp = mcp0 + grade * (i / 3.0 - 0.5) + rng.normal(0.0, _D(5))
        _finger(pose, i, side + rng.normal(0.0, _D(4)), mcp, pip, _dip(rng, pip))
    _thumb(
        pose,
        rng.uniform(_D(0), _D(55)),
        rng.uniform(_D(-15), _D(35)),
        rng.uniform(_D(0), _D(40)),
        rng.uniform(_D(-5), _D(45)),
    )
    return pose


_SAMPLERS = {
    "three_finger": three_finger,
    "power": power,
    "hook": hook,
    "press": press,
    "sweep": sweep,
    "general": hh.sample_pose,
}


def sample_pose_v3(rng: np.random.Generator, family: str | None = None) -> tuple[np.ndarray, str]:
    """One pose from the v3 prior (clipped to the anatomical limits) and its family name."""
    if family is None:
        family = FAMILIES[int(rng.choice(len(FAMILIES), p=np.asarray(WEIGHTS) / sum(WEIGHTS)))]
    pose = _SAMPLERS[family](rng)
    return np.clip(pose, hh.POSE_LOWER, hh.POSE_UPPER), family


def min_distance(poses: np.ndarray, references: np.ndarray) -> np.ndarray:
    """For each pose (n, 20), the smallest max-abs-angle distance [rad] to any reference (m, 20)."""
    poses = np.atleast_2d(np.asarray(poses, float))
    refs = np.atleast_2d(np.asarray(references, float))
    d = np.abs(poses[:, None, :] - refs[None, :, :]).max(axis=2)
    return d.min(axis=1)
