"""The ``teachnet`` target source for task scenarios (the seed's Algorithm 1, end to end).

The scenario's demonstrator reference (Shadow joint angles over time) is turned into the
pose of the *human* hand model, which is rendered as a depth image at camera rate (30 Hz),
preprocessed and fed to the shipped TeachNet; its prediction is the controller's target.
So the controller sees what a teleoperated Shadow hand would: the demonstrator's intent
through TeachNet's errors, at camera rate, with "no hand" frames as NaN targets that the
TargetFilter rejects (holding the last valid target).

Human pose from the Shadow reference: the demonstrator's *key poses* are converted to human
poses once (below), and the human hand moves between them with the same minimum-jerk
profile as the Shadow reference. Each of the human model's 20 pose angles follows one
Shadow joint, ``p_k = p0_k + (q_j − q0_j) / J_jk``, where ``J_jk`` is the sensitivity of
the retargeted Shadow joint j to the human angle k, measured once by finite differences
through :class:`~compliant_hand.vision.retarget.Retargeter` around a half-flexed pose (so
the map is the local inverse of the project's own retargeting, not a guess of signs). The
pairing is by anatomy (index ↔ FF, middle ↔ MF, ring ↔ RF, pinky ↔ LF; abduction ↔ J4,
MCP ↔ J3, PIP ↔ J2, DIP ↔ J1); each thumb angle takes the thumb joint it moves most.
Poses are clipped to the human model's anatomical limits, then refined by a few fixed-point
iterations through the retargeting. Requires the ``vision`` extra.
"""

from __future__ import annotations

import numpy as np

from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.scenarios.demonstrator import minimum_jerk

_FINGER_OF = {"index": "FF", "middle": "MF", "ring": "RF", "pinky": "LF"}
_JOINT_OF = {"abd": "J4", "mcp": "J3", "pip": "J2", "dip": "J1"}
_CALIBRATION: dict[str, tuple] = {}
_KEY_POSES: dict[tuple[str, int], np.ndarray] = {}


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


class TeachNetScenarioSource:
    """Callable ``t -> q_d`` for :func:`~compliant_hand.rollout.run_episode` (see module doc).

    Args:
        task: the running :class:`~compliant_hand.scenarios.task.Task`.
        checkpoint: TeachNet safetensors file (default: the shipped one).
        seed: seeds the depth sensor noise.
    """

    name = "teachnet"

    def __init__(self, task, checkpoint=None, *, seed: int = 0):
        from compliant_hand.vision.source import TeachNetTargetSource

        self.task = task
        self.source = TeachNetTargetSource(checkpoint, task.hand, seed=seed)
        self._held_joints = np.array(
            [i for i, n in enumerate(task.hand.joint_names) if "WRJ" in n], dtype=int
        )
        self._missing = np.full(task.hand.nv, np.nan)
        key = (task.spec.name, task.spec.version)
        if key not in _KEY_POSES:
            from compliant_hand.vision.retarget import Retargeter

            retargeter = Retargeter(task.hand)
            poses = [
                human_pose_from_shadow(task.hand, q, refine=4, retargeter=retargeter)
                for q in task.reference.poses
            ]
            _KEY_POSES[key] = np.array(poses)
        self.human_poses = _KEY_POSES[key]  # (K, 20), at task.reference.times

    def reset(self) -> None:
        """Start an episode (forget the held camera frame)."""
        self.source.reset()

    def __call__(self, t: float) -> np.ndarray:
        """Target at time ``t`` [s]: TeachNet's prediction of the latest frame, NaN if no hand."""
        pose = minimum_jerk(self.task.reference.times, self.human_poses, t)
        q = self.source.target(pose, t)
        if q is None:
            return self._missing.copy()
        q = np.asarray(q, dtype=float)
        q[self._held_joints] = self.task.q0[self._held_joints]  # the seed holds the wrist
        return q

    def params(self) -> dict:
        """JSON-serialisable description for result files."""
        return {"name": self.name, "rate_hz": float(self.source.rate)}


def make_source(name: str, task, seed: int):
    """Target source ``name`` ("scripted" | "teachnet") for one episode of ``task``."""
    if name == "scripted":
        return None  # run_episode's default: the TeachNet-like scripted stream
    if name == "teachnet":
        return TeachNetScenarioSource(task, seed=seed)
    raise InvalidParameterError(f"unknown target source {name!r}; valid: scripted, teachnet")
