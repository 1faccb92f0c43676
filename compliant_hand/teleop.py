"""The live teleoperation loop (the seed's Algorithm 1) with sources, pacing and recording.

One control step (1 kHz, the plant's timestep)::

    q_des = source(t)                   # sense: scripted demonstrator, TeachNet, recorded stream
    out   = controller.compute(q, v, q_des, dt)   # filter (TargetFilter), gains, torque
    sim.step(out.tau)                   # MuJoCo
    every log_every steps: record; every viz_every records: viewer.update(...)

With ``realtime=True`` a :class:`RateLimiter` paces the loop to wall time, one deadline
per recorded sample (``log_every`` control steps, 10 ms by default), and counts the
deadlines it missed; otherwise the loop runs as fast as it can. The clock is injected
(:class:`WallClock` or a :class:`FakeClock` in tests). Ctrl-C (KeyboardInterrupt) stops
the loop after the current step; the recording so far is kept and saved atomically.

Target sources are callables ``t -> q_des (nv,)`` (``None``: no new target, the
controller's TargetFilter holds the last one), optionally with ``reset()`` and ``name``.

Depth cameras
-------------
A :class:`DepthCamera` is anything with ``start()``, ``read() -> DepthFrame | None``
(non-blocking: ``None`` when no new frame) and ``stop()``; frames are metric depth
images (float32, metres, 0 = no data). :class:`CameraTargetSource` turns a camera and a
TeachNet source into a target source (one inference per new frame, held in between).
:class:`RealSenseCamera` implements it with ``pyrealsense2`` (``pip install
compliant_hand[camera]``); :class:`FakeDepthCamera` replays recorded frames.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from compliant_hand.exceptions import CompliantHandError
from compliant_hand.rollout import LOG_EVERY, EpisodeLog, EpisodeRecorder


# --------------------------------------------------------------------------- clocks
class Clock(Protocol):
    """Time source of the rate limiter."""

    def now(self) -> float:
        """Seconds, monotonic."""

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds``."""


class WallClock:
    """``time.perf_counter`` and ``time.sleep``."""

    def now(self) -> float:  # noqa: D102
        return time.perf_counter()

    def sleep(self, seconds: float) -> None:  # noqa: D102
        if seconds > 0:
            time.sleep(seconds)


class FakeClock:
    """A clock that only moves when told: ``sleep`` advances it, ``advance`` simulates work."""

    def __init__(self, start: float = 0.0):
        self.t = float(start)
        self.slept = 0.0

    def now(self) -> float:  # noqa: D102
        return self.t

    def sleep(self, seconds: float) -> None:  # noqa: D102
        if seconds > 0:
            self.t += seconds
            self.slept += seconds

    def advance(self, seconds: float) -> None:
        """Time spent computing."""
        self.t += seconds


class RateLimiter:
    """Paces ticks to ``period`` seconds of ``clock`` time and counts missed deadlines.

    Call :meth:`wait` at the end of each tick. A tick that ends after its deadline is a
    miss; the schedule then restarts from now (no burst of catch-up ticks).
    """

    def __init__(self, period: float, clock: Clock | None = None):
        if not period > 0:
            raise CompliantHandError(f"period must be > 0 s, got {period}")
        self.period = float(period)
        self.clock = clock if clock is not None else WallClock()
        self.start = self.clock.now()
        self.deadline = self.start + self.period
        self.ticks = 0
        self.missed = 0
        self.max_late = 0.0

    def wait(self) -> bool:
        """Sleep until this tick's deadline; return False (and count it) if it was missed."""
        self.ticks += 1
        now = self.clock.now()
        late = now - self.deadline
        if late > 1e-9:
            self.missed += 1
            self.max_late = max(self.max_late, late)
            self.deadline = now + self.period
            return False
        self.clock.sleep(self.deadline - now)
        self.deadline += self.period
        return True

    def stats(self) -> dict[str, float]:
        """``ticks``, ``missed``, ``max_late_s``, ``elapsed_s``."""
        return {
            "ticks": self.ticks,
            "missed": self.missed,
            "max_late_s": self.max_late,
            "elapsed_s": self.clock.now() - self.start,
            "period_s": self.period,
        }


# --------------------------------------------------------------------------- sources
class ScriptedSource:
    """The task's TeachNet-like demonstrator stream (``task.teleop_targets(seed)``)."""

    name = "scripted"

    def __init__(self, task, seed: int = 0):
        self.task, self.seed = task, seed
        self.reset()

    def reset(self) -> None:  # noqa: D102
        self._targets = self.task.teleop_targets(self.seed)

    def __call__(self, t: float) -> np.ndarray:  # noqa: D102
        return self._targets(t)


class ReplaySource:
    """A recorded target stream: an episode's logged ``q_des`` (zero-order hold in time)."""

    name = "replay"

    def __init__(self, path: str | Path, joint_names: Sequence[str] | None = None):
        path = Path(path)
        if not path.is_file():
            raise CompliantHandError(f"replay file {path} does not exist")
        log = EpisodeLog.load(path)
        if "q_des" not in log.arrays or len(log.arrays["q_des"]) == 0:
            raise CompliantHandError(f"{path} has no recorded target stream (q_des)")
        names = log.meta.get("joint_names")
        if joint_names is not None and names is not None and list(names) != list(joint_names):
            raise CompliantHandError(
                f"{path} was recorded with joints {names}, the hand has {list(joint_names)}"
            )
        self.path = path
        self.t = np.asarray(log.arrays["t"], float)
        self.q_des = np.asarray(log.arrays["q_des"], float)
        self.duration = float(self.t[-1])

    def reset(self) -> None:  # noqa: D102
        pass

    def __call__(self, t: float) -> np.ndarray:  # noqa: D102
        i = int(np.searchsorted(self.t, t + 1e-12, side="right")) - 1
        return self.q_des[max(i, 0)].copy()


@dataclass
class DepthFrame:
    """One depth image [m] (float32, 0 = no data) and its capture time [s]."""

    depth: np.ndarray
    t: float


class DepthCamera(Protocol):
    """A depth camera: ``start()``, non-blocking ``read()`` (None: no new frame), ``stop()``."""

    def start(self) -> None:
        """Open the device."""

    def read(self) -> DepthFrame | None:
        """The newest frame since the last read, or None."""

    def stop(self) -> None:
        """Close the device."""


class FakeDepthCamera:
    """Replays recorded depth frames: one new frame each ``period`` seconds of source time."""

    def __init__(self, frames: Sequence[np.ndarray], period: float = 1 / 30):
        self.frames = [np.asarray(f, dtype=np.float32) for f in frames]
        self.period = period
        self.started = False
        self._k = 0
        self.now = 0.0  # set by CameraTargetSource before each read

    def start(self) -> None:  # noqa: D102
        self.started = True
        self._k = 0

    def read(self) -> DepthFrame | None:  # noqa: D102
        if not self.started:
            raise CompliantHandError("camera not started")
        if self._k >= len(self.frames) or self.now + 1e-12 < self._k * self.period:
            return None
        frame = DepthFrame(self.frames[self._k], self._k * self.period)
        self._k += 1
        return frame

    def stop(self) -> None:  # noqa: D102
        self.started = False


class RealSenseCamera:
    """Intel RealSense depth stream via ``pyrealsense2`` (the ``camera`` extra).

    Args:
        width, height, fps: depth stream mode.
        serial: device serial number (default: the first device).
    """

    def __init__(self, width: int = 640, height: int = 480, fps: int = 30, serial: str | None = None):
        self.width, self.height, self.fps, self.serial = width, height, fps, serial
        self._pipe: Any = None  # pyrealsense2.pipeline (untyped)
        self._last = -1

    @staticmethod
    def _rs():
        try:
            import pyrealsense2 as rs
        except ImportError:
            raise CompliantHandError(
                "the RealSense camera needs pyrealsense2: install compliant_hand[camera] "
                "(pip install 'compliant_hand[camera]')"
            ) from None
        return rs

    def start(self) -> None:  # noqa: D102
        rs = self._rs()
        self._pipe = rs.pipeline()
        cfg = rs.config()
        if self.serial:
            cfg.enable_device(self.serial)
        cfg.enable_stream(rs.stream.depth, self.width, self.height, rs.format.z16, self.fps)
        profile = self._pipe.start(cfg)
        self._scale = float(profile.get_device().first_depth_sensor().get_depth_scale())

    def read(self) -> DepthFrame | None:  # noqa: D102
        if self._pipe is None:
            raise CompliantHandError("camera not started")
        frames = self._pipe.poll_for_frames()
        if not frames:
            return None
        depth = frames.get_depth_frame()
        if not depth or depth.get_frame_number() == self._last:
            return None
        self._last = depth.get_frame_number()
        img = np.asanyarray(depth.get_data()).astype(np.float32) * self._scale
        return DepthFrame(img, float(depth.get_timestamp()) * 1e-3)

    def stop(self) -> None:  # noqa: D102
        if self._pipe is not None:
            self._pipe.stop()
            self._pipe = None


class CameraTargetSource:
    """Depth camera -> TeachNet (``target_from_depth``) -> q_des, held between frames.

    Args:
        camera: a :class:`DepthCamera`.
        net: anything with ``target_from_depth(depth) -> q | None``
            (:class:`~compliant_hand.vision.source.TeachNetTargetSource`).
    """

    name = "teachnet"

    def __init__(self, camera: DepthCamera, net):
        self.camera, self.net = camera, net
        self.frames = 0
        self._held: np.ndarray | None = None
        self._started = False

    def reset(self) -> None:  # noqa: D102
        if self._started:
            self.camera.stop()
        self.camera.start()
        self._started = True
        self._held = None
        self.frames = 0

    def __call__(self, t: float) -> np.ndarray | None:  # noqa: D102
        if not self._started:
            self.reset()
        if hasattr(self.camera, "now"):
            self.camera.now = t
        frame = self.camera.read()
        if frame is not None:
            self.frames += 1
            q = self.net.target_from_depth(frame.depth)
            if q is not None:
                self._held = np.asarray(q, float)
        return None if self._held is None else self._held.copy()

    def close(self) -> None:
        """Stop the camera."""
        if self._started:
            self.camera.stop()
            self._started = False


def teachnet_net(hand, checkpoint: str | Path | None = None):
    """The TeachNet target source, or a clear error when no checkpoint exists."""
    try:
        from compliant_hand.vision.teachnet import SHIPPED
    except ImportError as exc:
        raise CompliantHandError(f"the teachnet source needs the vision extra (torch): {exc}") from None
    path = Path(checkpoint) if checkpoint is not None else SHIPPED
    if not path.is_file():
        raise CompliantHandError(
            f"no TeachNet checkpoint at {path}: train one (compliant-hand teachnet train ...) "
            "and pass --checkpoint, or use --source scripted"
        )
    from compliant_hand.vision.source import TeachNetTargetSource

    return TeachNetTargetSource(path, hand)


def make_source(
    kind: str,
    task,
    *,
    seed: int = 0,
    replay_file: str | Path | None = None,
    checkpoint: str | Path | None = None,
    camera: DepthCamera | None = None,
):
    """A target source by name: ``scripted``, ``teachnet`` (depth camera) or ``replay``."""
    if kind == "scripted":
        return ScriptedSource(task, seed)
    if kind == "replay":
        if replay_file is None:
            raise CompliantHandError("--source replay needs --replay-file EPISODE.npz")
        return ReplaySource(replay_file, task.hand.joint_names)
    if kind == "teachnet":
        net = teachnet_net(task.hand, checkpoint)
        return CameraTargetSource(camera if camera is not None else RealSenseCamera(), net)
    raise CompliantHandError(f"unknown source {kind!r}; valid: scripted, teachnet, replay")


# --------------------------------------------------------------------------- loop
@dataclass
class TeleopResult:
    """What :func:`run_teleop` returns."""

    log: EpisodeLog
    path: Path | None
    interrupted: bool
    rate: dict[str, float] | None
    steps: int
    extra_files: list[Path] = field(default_factory=list)


def run_teleop(
    task,
    controller,
    source: Callable[[float], Any],
    *,
    duration: float | None = None,
    realtime: bool = False,
    clock: Clock | None = None,
    viewer=None,
    viz_every: int = 4,
    log_every: int = LOG_EVERY,
    out: str | Path | None = None,
    seed: int = 0,
    on_step: Callable[[int, float], None] | None = None,
) -> TeleopResult:
    """Run the live loop until ``duration`` (default the task's) or Ctrl-C; save the recording.

    Args:
        task: the compiled scenario (reset here).
        controller: built for ``task.hand``; reset to ``task.q0``.
        source: ``t -> q_des`` (None: hold the last target).
        duration: seconds of simulated time.
        realtime: pace to ``clock`` (one deadline per recorded sample) and count misses.
        clock: the rate limiter's clock (default wall time).
        viewer: a :class:`~compliant_hand.viz.viewer.HandViewer` updated every
            ``viz_every`` recorded samples, or None.
        out: folder for ``episode.npz`` (written atomically, also after Ctrl-C).
        viz_every: recorded samples between viewer updates.
        log_every: control steps between recorded samples (and realtime deadlines).
        seed: written into the recording's metadata.
        on_step: called as ``on_step(k, t)`` after every control step (tests, progress).
    """
    sim = task.sim
    dt = sim.timestep
    duration = task.spec.duration if duration is None else float(duration)
    n_steps = int(round(duration / dt))
    task.reset()
    controller.reset(task.q0)
    if hasattr(source, "reset"):
        source.reset()
    limiter = RateLimiter(log_every * dt, clock) if realtime else None
    recorder = EpisodeRecorder(task)
    q_des = task.q0.copy()
    interrupted = False
    k = 0
    try:
        for k in range(n_steps):
            t = k * dt
            task.apply_events(t)
            state = sim.state()
            target = source(t)
            if target is not None:
                q_des = np.asarray(target, float)
            out_c = controller.compute(state.q, state.v, q_des, dt)
            sim.step(out_c.tau)
            contacts = task.hand_object_contacts()
            recorder.add_contacts(contacts)
            if k % log_every == 0:
                recorder.sample(t, state.q, state.v, out_c, contacts)
                n_logged = len(recorder.logs["t"])
                if viewer is not None and (n_logged - 1) % max(1, viz_every) == 0:
                    viewer.update(
                        sim.data,
                        {
                            "stiffness": out_c.stiffness,
                            "damping": out_c.damping,
                            "feedforward": out_c.feedforward,
                        },
                        contacts,
                    )
            if on_step is not None:
                on_step(k, t)
            if limiter is not None and (k + 1) % log_every == 0:
                limiter.wait()
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if hasattr(source, "close"):
            source.close()
    log = _make_log(recorder, controller, source, seed, log_every, interrupted, limiter)
    path = None
    if out is not None:
        path = log.save(Path(out) / "episode.npz")
    return TeleopResult(log, path, interrupted, limiter.stats() if limiter else None, k + 1 if n_steps else 0)


def _make_log(recorder, controller, source, seed, log_every, interrupted, limiter) -> EpisodeLog:
    arrays = recorder.arrays()
    meta = recorder.meta(controller, seed, getattr(source, "name", type(source).__name__), (), log_every)
    meta["interrupted"] = bool(interrupted)
    meta["realtime"] = limiter.stats() if limiter is not None else None
    m: dict[str, float] = {}
    if len(arrays["t"]):
        try:
            m = recorder.metrics(arrays, meta)
        except (ValueError, IndexError, KeyError):  # pragma: no cover - very short recordings
            pass
    return EpisodeLog(arrays, meta, m)
