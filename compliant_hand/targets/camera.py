"""Depth cameras and the camera-driven TeachNet source (live teleoperation).

A :class:`DepthCamera` is anything with ``start()``, ``read() -> DepthFrame | None``
(non-blocking: ``None`` when no new frame) and ``stop()``; frames are metric depth
images (float32, metres, 0 = no data). :class:`CameraTargetSource` turns a camera and a
TeachNet reader into a target source (one inference per new frame, held in between;
None until the first frame with a hand). :class:`RealSenseCamera` implements the camera
with ``pyrealsense2`` (``pip install 'compliant_hand[camera]'``); :class:`FakeDepthCamera`
replays recorded frames.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from compliant_hand.exceptions import CompliantHandError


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
            (:class:`~compliant_hand.targets.teachnet.TeachNetTargetSource`).
    """

    name = "teachnet-camera"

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

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name, "camera": type(self.camera).__name__, "frames": self.frames}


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
    from compliant_hand.targets.teachnet import TeachNetTargetSource

    return TeachNetTargetSource(path, hand)
