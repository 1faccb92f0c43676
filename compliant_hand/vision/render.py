"""Depth rendering (MuJoCo offscreen) and TeachNet's preprocessing, torch-free.

* :class:`HumanRenderer` draws the parametric human hand (capsules + a box palm + a
  forearm stub, one mocap body each) and :class:`RobotRenderer` the Shadow hand from
  ``compliant_hand.sim.scene.build_hand_spec`` (forearm hidden, wrist kept), from the
  same virtual camera: a 160x160 pinhole (``fovy`` 45 deg) looking at the palm from the
  palmar (-y) side, the way the seed's RealSense sees the demonstrator's hand, with
  azimuth / elevation / distance jitter (:func:`sample_camera`).
* :func:`add_sensor_noise`: 1 mm quantisation, z^2-growing Gaussian noise, edge dropout,
  random holes (for human images only; robot images are clean).
* :func:`preprocess`: the TeachNet normalisation. Foreground = finite depth in
  (0, ``max_depth``]; no foreground (fewer than ``min_pixels``) -> ``None`` ("no hand").
  Crop = foreground bounding box + ``margin`` px, widened to a square about its centre
  (pixels outside the image count as background, i.e. padded instead of clipped);
  reference depth d0 = mean depth of the inner-edge pixels (foreground pixels with a
  4-neighbour that is background); depth -> clip((d - d0) / 0.125 m, -1, 1) (near = -1),
  background = +1; bilinear resize to 100x100; float32.

The OpenGL backend: ``MUJOCO_GL`` defaults to ``egl`` if unset when this module is
imported first; if creating a renderer fails, :class:`RenderBackendError` says to try
``MUJOCO_GL=osmesa``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

_USER_GL = bool(os.environ.get("MUJOCO_GL", "").strip())
os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from compliant_hand.exceptions import CompliantHandError, InvalidParameterError  # noqa: E402
from compliant_hand.vision import human_hand as hh  # noqa: E402

IMAGE_SIZE = 160  # virtual camera resolution
FOVY_DEG = 45.0
CROP_SIZE = 100
CUBE_HALF = 0.125  # [m] depth window half width
MARGIN_PX = 10
MAX_DEPTH = 0.6  # [m] foreground gate of the virtual camera
MIN_PIXELS = 30
PREPROCESS_VERSION = "crop-bbox+10px-square-pad/d0-inner-edge-mean/cube0.125/bilinear100/bg+1/v1"
PALM_TARGET = np.array([0.0, -0.01, 0.29])  # world point the camera looks at (Shadow palm centre)
HUMAN_WRIST = np.array([0.0, -0.01, 0.215])  # world position of the human wrist keypoint


class RenderBackendError(CompliantHandError):
    """No OpenGL backend for MuJoCo offscreen rendering could be created."""


class InvalidImageError(CompliantHandError, ValueError):
    """A depth image has the wrong type, dtype or shape."""


@dataclass(frozen=True)
class Camera:
    """A free camera: look-at point [m], distance [m], azimuth / elevation [deg] (MuJoCo's)."""

    lookat: tuple = tuple(PALM_TARGET)
    distance: float = 0.36
    azimuth: float = 90.0  # 90 deg: camera on the -y (palmar) side
    elevation: float = 0.0

    def mjv(self) -> mujoco.MjvCamera:
        """This camera as a MuJoCo free camera."""
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = self.lookat
        cam.distance, cam.azimuth, cam.elevation = self.distance, self.azimuth, self.elevation
        return cam

    def as_array(self) -> np.ndarray:
        """(lookat x, y, z, distance, azimuth, elevation) as float32."""
        return np.array([*self.lookat, self.distance, self.azimuth, self.elevation], dtype=np.float32)


def sample_camera(rng: np.random.Generator) -> Camera:
    """A view from the operating cone on the palmar side (0.30-0.42 m, +-35 deg, -35..25 deg)."""
    jitter = rng.normal(0.0, 0.01, 3)
    return Camera(
        lookat=tuple(PALM_TARGET + jitter),
        distance=float(rng.uniform(0.30, 0.42)),
        azimuth=float(90.0 + rng.uniform(-35.0, 35.0)),
        elevation=float(rng.uniform(-35.0, 25.0)),
    )


def _backends() -> list[str]:
    """Backends to try: the user's MUJOCO_GL if set, else egl then osmesa."""
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if _USER_GL:
        return [user]
    return ["egl", "osmesa"]


def _use_backend(name: str) -> None:
    """Point MuJoCo's Renderer at one GL backend (even if mujoco was imported first)."""
    import importlib

    gl: Any  # a mujoco gl_context module, patched below
    try:
        gl = importlib.import_module("mujoco.rendering.classic.gl_context")
    except ImportError:  # older layout
        gl = importlib.import_module("mujoco.gl_context")
    gl.GLContext = importlib.import_module(f"mujoco.{name}").GLContext


_CHOSEN: list[str] = []


def _make_renderer(model: mujoco.MjModel, size: int) -> mujoco.Renderer:
    errors = []
    for name in _CHOSEN or _backends():
        try:
            if not _USER_GL:
                _use_backend(name)
            renderer = mujoco.Renderer(model, size, size)
        except Exception as exc:  # mujoco raises various types for missing GL
            errors.append(f"{name}: {exc}")
            continue
        _CHOSEN[:] = [name]
        renderer.enable_depth_rendering()
        return renderer
    raise RenderBackendError(
        "MuJoCo offscreen rendering failed (" + "; ".join(errors) + "). Install an EGL driver (GPU or Mesa) "
        "and set MUJOCO_GL=egl, or install OSMesa and set MUJOCO_GL=osmesa, before starting Python."
    )


class _DepthRenderer:
    def __init__(self, model: mujoco.MjModel, size: int, hidden_groups=()):
        self.model = model
        self.model.vis.global_.fovy = FOVY_DEG
        self.model.vis.map.znear = 0.01
        self.model.vis.map.zfar = 2.0
        self.data = mujoco.MjData(model)
        self.size = int(size)
        self.renderer = _make_renderer(model, self.size)
        self.option = mujoco.MjvOption()
        for g in hidden_groups:
            self.option.geomgroup[g] = 0

    def _render(self, camera: Camera) -> np.ndarray:
        mujoco.mj_kinematics(self.model, self.data)
        self.renderer.update_scene(self.data, camera.mjv(), self.option)
        depth = np.array(self.renderer.render(), dtype=np.float32)
        depth[depth > 0.99 * self.model.stat.extent * self.model.vis.map.zfar] = 0.0  # nothing hit
        return depth

    def close(self) -> None:
        self.renderer.close()

    @property
    def focal(self) -> float:
        return 0.5 * self.size / np.tan(np.deg2rad(FOVY_DEG) / 2)


def _quat_z_to(v: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) rotating +z onto v."""
    v = v / np.linalg.norm(v)
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ v)
    if c < -0.999999:
        return np.array([0.0, 1.0, 0.0, 0.0])
    axis = np.cross(z, v)
    q = np.array([1.0 + c, *axis])
    return q / np.linalg.norm(q)


class HumanRenderer(_DepthRenderer):
    """Depth images of the parametric human hand; call :meth:`set_shape` per subject."""

    N_CAPSULES = len(hh.SEGMENTS) + 1

    def __init__(self, size: int = IMAGE_SIZE):
        spec = mujoco.MjSpec()
        spec.modelname = "human_hand"
        for i in range(self.N_CAPSULES):
            body = spec.worldbody.add_body(name=f"seg{i}", mocap=True)
            body.add_geom(name=f"seg{i}", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.01, 0.01, 0])
        palm = spec.worldbody.add_body(name="palm", mocap=True)
        palm.add_geom(name="palm", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.04, 0.01, 0.05])
        model = spec.compile()
        model.stat.extent = 1.0
        super().__init__(model, size)
        self.shape = hh.HandShape.average()

    def set_shape(self, shape: hh.HandShape) -> None:
        """Use ``shape`` (one subject's geometry) for the next renders."""
        self.shape = shape

    def render(self, kp_hand: np.ndarray, camera: Camera, wrist: np.ndarray = HUMAN_WRIST) -> np.ndarray:
        """Depth [m] (size x size, 0 = nothing) of keypoints given in the hand frame."""
        kp = hh.validate_keypoints(kp_hand) + np.asarray(wrist)
        m, d = self.model, self.data
        half: float | np.ndarray
        for i, (a, b, r) in enumerate(hh.capsules(self.shape, kp)):
            half = 0.5 * float(np.linalg.norm(b - a))
            gid = i
            m.geom_size[gid, :2] = [r, max(half, 1e-4)]
            m.geom_rbound[gid] = r + half
            d.mocap_pos[i] = 0.5 * (a + b)
            d.mocap_quat[i] = _quat_z_to(b - a) if half > 1e-6 else [1, 0, 0, 0]
        centre, R, half = hh.palm_box(self.shape, kp)
        gid = self.N_CAPSULES
        m.geom_size[gid] = half
        m.geom_rbound[gid] = float(np.linalg.norm(half))
        d.mocap_pos[gid] = centre
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, R.reshape(-1))
        d.mocap_quat[gid] = quat
        return self._render(camera)


class RobotRenderer(_DepthRenderer):
    """Depth images of the Shadow hand (forearm hidden) at a HandModel configuration."""

    def __init__(self, hand, size: int = IMAGE_SIZE):
        from compliant_hand.sim import JointMap
        from compliant_hand.sim.scene import build_hand_spec

        spec = build_hand_spec(hand)
        for g in spec.geoms:
            if g.name.startswith("rh_forearm"):
                g.group = 3
        model = spec.compile()
        super().__init__(model, size, hidden_groups=(3,))
        self.qpos_index = JointMap(hand.joint_names, model).qpos_index
        self.nq = len(hand.joint_names)

    def render(self, q: np.ndarray, camera: Camera) -> np.ndarray:
        """Depth [m] (size x size, 0 = nothing hit) of the hand at ``q`` (HandModel order)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,) or not np.all(np.isfinite(q)):
            raise InvalidParameterError(f"q must be a finite ({self.nq},) vector, got shape {q.shape}")
        self.data.qpos[:] = 0
        self.data.qpos[self.qpos_index] = q
        return self._render(camera)


def add_sensor_noise(depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """RealSense-like corruption: z^2 noise, 1 mm quantisation, edge dropout, holes."""
    out = depth.copy()
    fg = out > 0
    z = out[fg]
    sigma = 0.0008 + 0.0015 * (z / 0.4) ** 2
    out[fg] = np.round((z + rng.normal(0, 1, z.shape) * sigma) * 1000.0) / 1000.0
    edge = fg & ~(np.roll(fg, 1, 0) & np.roll(fg, -1, 0) & np.roll(fg, 1, 1) & np.roll(fg, -1, 1))
    drop = edge & (rng.uniform(size=out.shape) < 0.3)
    holes = fg & (rng.uniform(size=out.shape) < 0.01)
    out[drop | holes] = 0.0
    return out


@dataclass(frozen=True)
class Crop:
    """Square crop box in image pixels: rows [r0, r0+side), cols [c0, c0+side); reference depth d0."""

    r0: int
    c0: int
    side: int
    d0: float
    pixels: int


def check_depth(depth) -> np.ndarray:
    """Validate a depth image: 2-D float array (metres), at least 16x16. NaN/inf = missing."""
    if not isinstance(depth, np.ndarray):
        raise InvalidImageError(f"depth must be a numpy array, got {type(depth).__name__}")
    if depth.dtype not in (np.float32, np.float64):
        raise InvalidImageError(f"depth must be float32/float64 metres, got dtype {depth.dtype}")
    if depth.ndim != 2 or min(depth.shape) < 16:
        raise InvalidImageError(
            f"depth must be a 2-D image of at least 16x16 pixels, got shape {depth.shape}"
        )
    return depth


def find_crop(
    depth: np.ndarray, *, max_depth: float = MAX_DEPTH, margin: int = MARGIN_PX, min_pixels: int = MIN_PIXELS
) -> Crop | None:
    """The crop box and reference depth, or ``None`` if no hand is in range."""
    depth = check_depth(depth)
    with np.errstate(invalid="ignore"):
        fg = np.isfinite(depth) & (depth > 0) & (depth <= max_depth)
    n = int(fg.sum())
    if n < min_pixels:
        return None
    rows = np.flatnonzero(fg.any(axis=1))
    cols = np.flatnonzero(fg.any(axis=0))
    r_lo, r_hi = rows[0] - margin, rows[-1] + margin  # inclusive
    c_lo, c_hi = cols[0] - margin, cols[-1] + margin
    side = max(r_hi - r_lo + 1, c_hi - c_lo + 1)
    r0 = r_lo - (side - (r_hi - r_lo + 1)) // 2
    c0 = c_lo - (side - (c_hi - c_lo + 1)) // 2
    pad = np.pad(fg, 1, constant_values=False)
    inner = fg & ~(pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:])
    d0 = float(depth[inner].mean())
    return Crop(int(r0), int(c0), int(side), d0, n)


def resize_bilinear(img: np.ndarray, out: int) -> np.ndarray:
    """Bilinear resize of a square image to out x out (pixel centres aligned, edge clamp)."""
    n = img.shape[0]
    src = (np.arange(out) + 0.5) * (n / out) - 0.5
    src = np.clip(src, 0, n - 1)
    i0 = np.floor(src).astype(int)
    i1 = np.minimum(i0 + 1, n - 1)
    w = (src - i0).astype(np.float32)
    rows = img[i0] * (1 - w)[:, None] + img[i1] * w[:, None]
    return rows[:, i0] * (1 - w)[None, :] + rows[:, i1] * w[None, :]


def preprocess(
    depth: np.ndarray,
    *,
    max_depth: float = MAX_DEPTH,
    margin: int = MARGIN_PX,
    size: int = CROP_SIZE,
    min_pixels: int = MIN_PIXELS,
    return_crop: bool = False,
):
    """Depth image [m] -> TeachNet input (size x size float32 in [-1, 1]) or ``None`` (no hand).

    Raises :class:`InvalidImageError` for a wrong type, dtype or shape. NaN and inf pixels
    are treated as missing; an image with no pixel in range gives ``None``.
    """
    crop = find_crop(depth, max_depth=max_depth, margin=margin, min_pixels=min_pixels)
    if crop is None:
        return (None, None) if return_crop else None
    with np.errstate(invalid="ignore"):
        fg = np.isfinite(depth) & (depth > 0) & (depth <= max_depth)
    norm = np.ones(depth.shape, dtype=np.float32)
    norm[fg] = np.clip((depth[fg] - crop.d0) / CUBE_HALF, -1.0, 1.0)
    H, W = depth.shape
    canvas = np.ones((crop.side, crop.side), dtype=np.float32)
    r_a, r_b = max(crop.r0, 0), min(crop.r0 + crop.side, H)
    c_a, c_b = max(crop.c0, 0), min(crop.c0 + crop.side, W)
    canvas[r_a - crop.r0 : r_b - crop.r0, c_a - crop.c0 : c_b - crop.c0] = norm[r_a:r_b, c_a:c_b]
    out = resize_bilinear(canvas, size).astype(np.float32)
    return (out, crop) if return_crop else out


def to_uint8(img: np.ndarray) -> np.ndarray:
    """[-1, 1] float image -> uint8 0..255 (the on-disk form)."""
    return np.clip(np.round((img + 1.0) * 127.5), 0, 255).astype(np.uint8)


def from_uint8(img: np.ndarray) -> np.ndarray:
    """uint8 0..255 image -> float32 in [-1, 1]."""
    return img.astype(np.float32) / 127.5 - 1.0
