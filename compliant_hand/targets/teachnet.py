"""TeachNet as a target source: a human hand -> depth image -> TeachNet -> joint targets.

Contract (what a scenario can rely on)
--------------------------------------
* ``src = TeachNetTargetSource(checkpoint=SHIPPED, hand=HandModel.shadow_hand())``
  loads the safetensors checkpoint (never pickle) and checks its joint names against
  ``hand`` (by name) and its preprocessing against this package's; mismatch ->
  :class:`~compliant_hand.vision.teachnet.CheckpointMismatchError`.
* ``src.reset()`` forgets the held frame (call it at the start of every episode).
* ``src.target(x, t)`` with ``t`` the episode time [s] (non-decreasing between resets)
  and ``x`` the demonstrator's hand, either the 20 human joint angles of
  :mod:`~compliant_hand.vision.human_hand` (shape (20,)) or 21 keypoints (21, 3) in the
  human hand frame [m]. A new camera frame is taken when ``t`` reaches the next tick of
  the camera clock (``rate`` Hz, default 30): the *human* hand model is rendered from the
  fixed operating camera (with sensor noise), preprocessed, and the human branch of
  TeachNet predicts the 22 finger joints. Between ticks the last frame's result is held
  (no rendering, no inference), exactly like a 30 Hz camera feeding a 1 kHz controller.
  With ``latency_s`` > 0 the result of the frame captured at ``t_k`` becomes available
  only at ``t_k + latency_s`` (simulated time); until then the previous frame's result is
  returned (``None`` before the first frame is ready). ``latency_s=0`` (the default of
  this class): available at once.
* Return value: ``np.ndarray`` (hand.nq,) in **HandModel joint order**, wrist joints
  (``*WRJ*``) held at 0, finger joints mapped from TeachNet's order BY NAME; values are
  the raw network output [rad] (NOT clipped: the caller's TargetFilter clips to the
  limits and reports it). ``None`` when the frame has no hand in range, or the network
  output is non-finite: the caller's TargetFilter must treat it as a missing frame and
  hold the last target. ``target`` never raises for a missing hand; it raises
  ``InvalidStateError`` for input of the wrong shape / non-finite values, or ``t`` going
  backwards without ``reset()``.
* ``src.target_from_depth(depth)`` does one camera frame from a real depth image
  [m, float32/float64, 2-D] (same return convention, no clock).
* Counters: ``frames`` (camera frames processed), ``no_hand`` (frames that gave None),
  ``last_image`` (the last 100x100 network input or None), ``last_latency_s``.
* J1/J2: predicted separately; a J0-coupled plant commands J1 + J2.

:class:`RenderedTeachNetSource` drives it with a task's demonstrator (``--source
teachnet`` of ``run`` and ``compare``); :class:`~compliant_hand.targets.camera.CameraTargetSource`
drives :meth:`TeachNetTargetSource.target_from_depth` with a depth camera.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from compliant_hand.exceptions import InvalidParameterError, InvalidStateError
from compliant_hand.scenarios.demonstrator import minimum_jerk
from compliant_hand.vision import TEACHNET_JOINTS

if TYPE_CHECKING:
    from compliant_hand.vision.render import HumanRenderer

_KEY_POSES: dict[tuple[str, int], np.ndarray] = {}
#: rng stream of the per-trial draws of :class:`RenderedTeachNetSource`
TRIAL_STREAM = 0x7EAC4
#: the dataset seed and its held-out (test-split) subjects the trials draw a hand from
#: (data v3: 320 subjects, ``id % 10 == 0`` is the test split; never trained on)
DATA_SEED = 0
HELD_OUT_SUBJECTS = tuple(range(0, 320, 10))
CAMERA_SHIFT_M = 0.02
CAMERA_ANGLE_DEG = 5.0
#: vision latency [s] when the sidecar has no ``vision_latency_ms``: the sum of the
#: uncontended benchmarks/bench_teachnet.py medians on the 2-core CPU (render 2.9 ms +
#: preprocess 0.2 ms + inference 1.6 ms, + sensor noise), rounded up to 6 ms
DEFAULT_LATENCY_S = 0.006


class TeachNetTargetSource:
    """Human hand -> rendered depth at camera rate -> TeachNet -> q_d (see module doc)."""

    name = "teachnet-net"

    def __init__(
        self,
        checkpoint: str | Path | None = None,
        hand=None,
        *,
        rate: float = 30.0,
        camera=None,
        shape=None,
        noise: bool = True,
        seed: int = 0,
        threads: int = 2,
        latency_s: float = 0.0,
    ):
        import torch

        from compliant_hand.hand_model import HandModel
        from compliant_hand.vision import human_hand as hh
        from compliant_hand.vision import render as R
        from compliant_hand.vision.teachnet import SHIPPED, load_checkpoint

        if not rate > 0:
            raise InvalidParameterError(f"rate must be > 0 Hz, got {rate}")
        if not (np.isfinite(latency_s) and latency_s >= 0):
            raise InvalidParameterError(f"latency_s must be >= 0 [s], got {latency_s}")
        self.latency_s = float(latency_s)
        torch.set_num_threads(max(1, min(int(threads), 2)))
        self._torch, self._hh, self._R = torch, hh, R
        self.hand = hand if hand is not None else HandModel.shadow_hand()
        self.checkpoint = Path(checkpoint) if checkpoint is not None else SHIPPED
        self.net, self.meta = load_checkpoint(self.checkpoint, hand=self.hand)
        self.index = np.array([self.hand.joint_index(n) for n in TEACHNET_JOINTS])
        self.rate = float(rate)
        self.camera = camera if camera is not None else R.Camera()
        self.shape = shape if shape is not None else hh.HandShape.average()
        self.noise = bool(noise)
        self.seed = int(seed)
        self._renderer: HumanRenderer | None = None
        self.reset()

    def reset(self) -> None:
        """Forget the held frame, counters and noise state (start of an episode)."""
        self._rng = np.random.default_rng(self.seed)
        self._next_tick = 0  # index of the next camera frame
        self._last_t = -np.inf
        self._held: np.ndarray | None = None
        self._pending: list[tuple[float, np.ndarray | None]] = []  # (ready time, result)
        self.frames = 0
        self.no_hand = 0
        self.last_image: np.ndarray | None = None
        self.last_latency_s = 0.0

    def _keypoints(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape == (self._hh.N_POSE,):
            return self._hh.keypoints(self.shape, self._hh.check_pose(x))
        if x.shape == (self._hh.N_KEYPOINTS, 3):
            return self._hh.validate_keypoints(x)
        raise InvalidStateError(
            f"demonstrator input must be {self._hh.N_POSE} human joint angles or (21, 3) keypoints, "
            f"got shape {x.shape}"
        )

    def _infer(self, image: np.ndarray | None) -> np.ndarray | None:
        self.frames += 1
        self.last_image = image
        if image is None:
            self.no_hand += 1
            return None
        with self._torch.no_grad():
            q22 = self.net(self._torch.from_numpy(image)[None, None]).numpy()[0]
        if not np.all(np.isfinite(q22)):
            self.no_hand += 1
            return None
        q = np.zeros(self.hand.nq)
        q[self.index] = q22
        return q

    def target_from_depth(self, depth: np.ndarray) -> np.ndarray | None:
        """One frame from a depth image [m]; None if no hand is in range."""
        t0 = time.perf_counter()
        out = self._infer(self._R.preprocess(depth))
        self.last_latency_s = time.perf_counter() - t0
        return out

    def target(self, x, t: float) -> np.ndarray | None:
        """q_d (hand.nq,) or None; a new camera frame only at the 30 Hz ticks."""
        t = float(t)
        if not np.isfinite(t):
            raise InvalidStateError(f"t must be finite, got {t}")
        if t < self._last_t:
            raise InvalidStateError(
                f"t went backwards ({t} < {self._last_t}); call reset() for a new episode"
            )
        self._last_t = t
        if t + 1e-12 >= self._next_tick / self.rate:
            kp = self._keypoints(x)
            t0 = time.perf_counter()
            if self._renderer is None:
                self._renderer = self._R.HumanRenderer()
            self._renderer.set_shape(self.shape)
            depth = self._renderer.render(kp, self.camera)
            if self.noise:
                depth = self._R.add_sensor_noise(depth, self._rng)
            self._pending.append((t + self.latency_s, self._infer(self._R.preprocess(depth))))
            self.last_latency_s = time.perf_counter() - t0
            self._next_tick = int(np.floor(t * self.rate + 1e-9)) + 1
        while self._pending and self._pending[0][0] <= t + 1e-12:
            self._held = self._pending.pop(0)[1]
        return None if self._held is None else self._held.copy()

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {
            "name": self.name,
            "checkpoint": self.checkpoint.name,
            "rate_hz": self.rate,
            "seed": self.seed,
            "latency_s": self.latency_s,
        }


class RenderedTeachNetSource:
    """The scenario's demonstrator, rendered as a human hand and read by TeachNet.

    The demonstrator's key poses are turned into human hand poses once per scenario
    (:func:`~compliant_hand.targets.keypoints.human_pose_from_shadow`); the human hand
    moves between them with the Shadow reference's minimum-jerk profile, is rendered at
    the camera rate and read by :class:`TeachNetTargetSource`. The wrist joints are held
    at the task's initial pose (the seed fixes the wrist). A frame without a hand in
    range is a missing frame (None).

    What varies with the trial ``seed`` (each drawn from ``default_rng([TRIAL_STREAM, seed])``,
    so the same seed gives the same targets):

    * the demonstrator's hand shape: one of the held-out (test-split) subjects of the
      dataset, :data:`HELD_OUT_SUBJECTS` (id % 10 == 0), drawn exactly as the dataset draws it;
    * the camera pose: the operating camera with its look-at point moved by U(±2 cm) per
      axis, its distance by U(±2 cm), azimuth and elevation by U(±5°);
    * the sensor-noise stream.

    The vision stage's latency (render + preprocess + inference) is applied in simulated
    time: frame k, captured at its camera tick t_k, becomes the target at t_k + latency.
    The latency is a constant measured once on this machine with
    ``benchmarks/bench_teachnet.py`` and stored in the checkpoint sidecar
    (``vision_latency_ms``; :data:`DEFAULT_LATENCY_S` if the sidecar has none), so trials
    are reproducible (a wall-clock measurement per frame would not be).

    Args:
        task: the running :class:`~compliant_hand.scenarios.task.Task`.
        checkpoint: TeachNet safetensors file (default: the shipped one).
        seed: the trial seed (subject, camera jitter, sensor noise).
        latency_s: override the vision latency [s] (default: the sidecar's).
    """

    name = "teachnet"

    def __init__(self, task, checkpoint=None, *, seed: int = 0, latency_s: float | None = None):
        from compliant_hand.vision import human_hand as hh
        from compliant_hand.vision import render as R

        self.task = task
        self.seed = int(seed)
        rng = np.random.default_rng([TRIAL_STREAM, self.seed & 0xFFFFFFFF])
        self.subject = int(HELD_OUT_SUBJECTS[int(rng.integers(len(HELD_OUT_SUBJECTS)))])
        shape = hh.HandShape.sample(np.random.default_rng([DATA_SEED, self.subject]))
        d_look = rng.uniform(-CAMERA_SHIFT_M, CAMERA_SHIFT_M, 3)
        base = R.Camera()
        self.camera = R.Camera(
            lookat=tuple(np.asarray(base.lookat) + d_look),
            distance=float(base.distance + rng.uniform(-CAMERA_SHIFT_M, CAMERA_SHIFT_M)),
            azimuth=float(base.azimuth + rng.uniform(-CAMERA_ANGLE_DEG, CAMERA_ANGLE_DEG)),
            elevation=float(base.elevation + rng.uniform(-CAMERA_ANGLE_DEG, CAMERA_ANGLE_DEG)),
        )
        self.noise_seed = int(rng.integers(2**31))
        self.source = TeachNetTargetSource(
            checkpoint, task.hand, seed=self.noise_seed, camera=self.camera, shape=shape
        )
        if latency_s is None:
            latency_s = float(self.source.meta.get("vision_latency_ms", 1000 * DEFAULT_LATENCY_S)) / 1000.0
        if not (np.isfinite(latency_s) and latency_s >= 0):
            raise InvalidParameterError(f"latency_s must be >= 0 [s], got {latency_s}")
        self.source.latency_s = float(latency_s)
        self._held_joints = np.array(
            [i for i, n in enumerate(task.hand.joint_names) if "WRJ" in n], dtype=int
        )
        key = (task.spec.name, task.spec.version)
        if key not in _KEY_POSES:
            from compliant_hand.targets.keypoints import human_pose_from_shadow
            from compliant_hand.vision.retarget import Retargeter

            retargeter = Retargeter(task.hand)
            poses = [
                human_pose_from_shadow(task.hand, q, refine=4, retargeter=retargeter)
                for q in task.reference.poses
            ]
            _KEY_POSES[key] = np.array(poses)
        self.human_poses = _KEY_POSES[key]  # (K, 20), at task.reference.times

    def reset(self) -> None:
        """Start an episode (forget the held camera frame; restart this trial's noise stream)."""
        self.source.reset()

    def __call__(self, t: float) -> np.ndarray | None:
        """Target at time ``t`` [s]: TeachNet's prediction of the latest ready frame, None if none."""
        pose = minimum_jerk(self.task.reference.times, self.human_poses, t)
        q = self.source.target(pose, t)
        if q is None:
            return None
        q = np.asarray(q, dtype=float)
        q[self._held_joints] = self.task.q0[self._held_joints]  # the seed holds the wrist
        return q

    def params(self) -> dict:
        """JSON-serialisable description for result files."""
        return {
            "name": self.name,
            "rate_hz": float(self.source.rate),
            "seed": self.seed,
            "subject": self.subject,
            "camera": [round(float(v), 5) for v in self.camera.as_array()],
            "noise_seed": self.noise_seed,
            "latency_s": self.source.latency_s,
            "checkpoint": self.source.checkpoint.name,
        }
