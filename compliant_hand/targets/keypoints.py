"""From the robot's key poses back to a human hand: the local inverse of the retargeting.

The rendered TeachNet source (:mod:`compliant_hand.targets.teachnet`) needs the *human*
hand pose that a demonstrator would show for a Shadow pose. Each of the human model's 20
pose angles follows one Shadow joint, ``p_k = p0_k + (q_j − q0_j) / J_jk``, where ``J_jk``
is the sensitivity of the retargeted Shadow joint j to the human angle k, measured once by
finite differences through :class:`~compliant_hand.vision.retarget.Retargeter` around a
half-flexed pose (so the map is the local inverse of the project's own retargeting, not a
guess of signs). The pairing is by anatomy (index ↔ FF, middle ↔ MF, ring ↔ RF, pinky ↔
LF; abduction ↔ J4, MCP ↔ J3, PIP ↔ J2, DIP ↔ J1); each thumb angle takes the thumb joint
it moves most. Poses are clipped to the human model's anatomical limits, then refined by
a few fixed-point iterations through the retargeting. Requires the ``vision`` extra.
"""

from __future__ import annotations

import numpy as np

_FINGER_OF = {"index": "FF", "middle": "MF", "ring": "RF", "pinky": "LF"}
_JOINT_OF = {"abd": "J4", "mcp": "J3", "pip": "J2", "dip": "J1"}
_CALIBRATION: dict[str, tuple] = {}


def _calibrate(hand) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(p0, q0, joint index per pose angle, gain per pose angle) for ``hand`` (cached)."""
    if hand.name in _CALIBRATION:
        return _CALIBRATION[hand.name]
    from compliant_hand.vision import human_hand as hh
    from compliant_hand.vision.retarget import Retargeter

    shape = hh.HandShape.average()
    retargeter = Retargeter(hand)
    mid = 0.5 * (hh.POSE_LOWER + hh.POSE_UPPER)
    p0 = 0.6 * mid + 0.4 * np.clip(0.0, hh.POSE_LOWER, hh.POSE_UPPER)  # part-flexed, inside the limits
    q0 = retargeter.retarget(hh.keypoints(shape, p0)).q
    delta = 0.1
    sens = np.zeros((hand.nv, hh.N_POSE))
    for k in range(hh.N_POSE):
        p = p0.copy()
        p[k] += delta
        sens[:, k] = (retargeter.retarget(hh.keypoints(shape, p), q_init=q0).q - q0) / delta
    joints = np.zeros(hh.N_POSE, dtype=int)
    used: set[int] = set()
    for k, name in enumerate(hh.POSE_NAMES):
        finger, part = name.split("_", 1)
        if finger in _FINGER_OF:
            joints[k] = hand.joint_index(f"rh_{_FINGER_OF[finger]}{_JOINT_OF[part]}")
        else:  # thumb: the thumb joint this angle moves most, each used once
            candidates = [i for i, n in enumerate(hand.joint_names) if "THJ" in n and i not in used]
            joints[k] = max(candidates, key=lambda i: abs(sens[i, k]))
        used.add(int(joints[k]))
    gains = np.array([sens[joints[k], k] for k in range(hh.N_POSE)])
    gains = np.where(np.abs(gains) < 0.05, np.sign(gains + 1e-12) * 0.05, gains)  # guard near-zero
    _CALIBRATION[hand.name] = (p0, q0, joints, gains)
    return _CALIBRATION[hand.name]


def human_pose_from_shadow(hand, q: np.ndarray, *, refine: int = 0, retargeter=None) -> np.ndarray:
    """The human model's 20 pose angles [rad] whose retargeting approximates Shadow pose ``q``.

    Args:
        hand: the Shadow HandModel.
        q: Shadow joint angles (nv,) [rad].
        refine: fixed-point iterations ``p ← p + (q − retarget(p))_j / J_jk`` after the
            linear map (each costs one retargeting solve).
        retargeter: a :class:`~compliant_hand.vision.retarget.Retargeter` to reuse.
    """
    from compliant_hand.vision import human_hand as hh

    p0, q0, joints, gains = _calibrate(hand)
    q = np.asarray(q, float)
    pose = np.clip(p0 + (q[joints] - q0[joints]) / gains, hh.POSE_LOWER, hh.POSE_UPPER)
    if refine:
        from compliant_hand.vision.retarget import Retargeter

        retargeter = retargeter or Retargeter(hand)
        shape = hh.HandShape.average()
        q_now = None
        for _ in range(refine):
            q_now = retargeter.retarget(hh.keypoints(shape, pose), q_init=q_now).q
            pose = np.clip(pose + (q[joints] - q_now[joints]) / gains, hh.POSE_LOWER, hh.POSE_UPPER)
    return pose


def task_human_poses(tasks=None) -> tuple[dict, dict]:
    """The tasks' key poses as Shadow and human poses, for the TeachNet task-pose test set.

    Returns ``({task: (shadow poses (K, nv), human poses (K, 20), hand)}, {task: reason})``:
    every *distinct* pose of ``make_task(name).reference.poses`` for each task of ``tasks``
    (default: all registered), converted with :func:`human_pose_from_shadow` (4 refinement
    steps); a task whose scenario does not load is skipped, with the reason.
    """
    from compliant_hand.scenarios import ALL_TASKS, make_task
    from compliant_hand.vision.retarget import Retargeter

    out, skipped = {}, {}
    retargeter = None
    for name in tasks or ALL_TASKS:
        try:
            task = make_task(name)
        except Exception as exc:  # a scenario that does not load right now: reported, not fatal
            skipped[name] = f"{type(exc).__name__}: {exc}"
            continue
        if retargeter is None:
            retargeter = Retargeter(task.hand)
        poses: list[np.ndarray] = []
        for q in np.asarray(task.reference.poses, float):
            if not any(np.allclose(q, p, atol=1e-6) for p in poses):
                poses.append(q)
        human = [human_pose_from_shadow(task.hand, q, refine=4, retargeter=retargeter) for q in poses]
        out[name] = (np.array(poses), np.array(human), task.hand)
    return out, skipped
