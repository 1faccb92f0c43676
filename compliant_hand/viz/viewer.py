"""meshcat viewer of a Task: the MuJoCo scene's geoms, contacts and the gains on the hand.

This is the only module of the package that imports :mod:`meshcat` (the ``viz`` extra).

What is drawn
-------------
* Every geom of the task's MuJoCo model (hand links, task objects, supports, the
  world), mirrored at its simulated pose (``data.geom_xpos`` / ``data.geom_xmat``):
  boxes, spheres, capsules, cylinders, ellipsoids, planes and meshes. Paths are
  ``/meshcat/task/{hand,objects,scene}/<body>/<geom>``.
* Contact points (small spheres) and the contact force on the object as arrows,
  length :data:`ARROW_M_PER_N` per newton (capped at :data:`ARROW_MAX_M`), coloured
  by magnitude on the fixed ``inferno`` map over [0, :data:`FORCE_MAX_N`] N.
* Each hand link is coloured by the current value of *its joint* (the MuJoCo joint
  that moves the link, or the nearest moving ancestor) of one gain, switchable
  between ``stiffness`` (K_s), ``damping`` (K_d) and ``feedforward`` (v), on a FIXED
  colormap and range (:data:`GAIN_SCALES`): it never rescales to the data, so a
  colour means the same value in every frame and every episode. A legend (a
  textured colour bar with the quantity, unit and range) is placed in the scene.

The colour mapping is pure numpy (:func:`colormap`, :class:`GainScale`) so tests can
compare numbers; :attr:`HandViewer.link_colors` records the colour last sent for each
link and :attr:`HandViewer.paths` every scene path the viewer set.

Server: :meth:`HandViewer.serve` starts meshcat's server, which binds to 127.0.0.1
(meshcat's zmq and web sockets listen on the loopback interface only); the URL is
printed. :meth:`HandViewer.offline` records the same commands without any server (used
for the static HTML export of :mod:`compliant_hand.viz.replay` and the tests).
"""

from __future__ import annotations

import base64
import io
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import meshcat
import meshcat.geometry as mg
import mujoco
import numpy as np
import umsgpack

from compliant_hand.exceptions import InvalidParameterError

ROOT = "/meshcat/task"
QUANTITIES = ("stiffness", "damping", "feedforward")
FORCE_MAX_N = 5.0  # [N]: top of the force colormap
ARROW_M_PER_N = 0.01  # [m/N]: arrow length per newton
ARROW_MAX_M = 0.06  # [m]: longest arrow drawn
CONTACT_SLOTS = 24  # contact markers kept in the scene (extra contacts are not drawn)
COLOR_LEVELS = 256  # colours are quantised to this many levels before sending (live viewer)

# 17 evenly spaced samples of matplotlib's maps (RGB in [0, 1]); linear interpolation between.
_CMAPS = {
    "viridis": [
        [0.267, 0.0049, 0.3294],
        [0.2823, 0.095, 0.4173],
        [0.2788, 0.1755, 0.4834],
        [0.259, 0.2515, 0.5247],
        [0.2297, 0.3224, 0.5457],
        [0.1994, 0.3876, 0.5546],
        [0.1727, 0.4488, 0.5579],
        [0.149, 0.5081, 0.5572],
        [0.1276, 0.5669, 0.5506],
        [0.1206, 0.6258, 0.5335],
        [0.1579, 0.6838, 0.5017],
        [0.2461, 0.7389, 0.452],
        [0.3692, 0.7889, 0.3829],
        [0.516, 0.8312, 0.2943],
        [0.6785, 0.8637, 0.1895],
        [0.8456, 0.8873, 0.0997],
        [0.9932, 0.9062, 0.1439],
    ],
    "coolwarm": [
        [0.2298, 0.2987, 0.7537],
        [0.3042, 0.4069, 0.8453],
        [0.3837, 0.5102, 0.9178],
        [0.4677, 0.6056, 0.9685],
        [0.5543, 0.6901, 0.9955],
        [0.6408, 0.7608, 0.9978],
        [0.724, 0.8149, 0.9757],
        [0.8006, 0.8504, 0.93],
        [0.8674, 0.8644, 0.8626],
        [0.9256, 0.8255, 0.7711],
        [0.9595, 0.767, 0.6741],
        [0.9697, 0.6905, 0.5751],
        [0.9567, 0.598, 0.4773],
        [0.9214, 0.4914, 0.3834],
        [0.8654, 0.3711, 0.2958],
        [0.7906, 0.2314, 0.2162],
        [0.7057, 0.0156, 0.1502],
    ],
    "inferno": [
        [0.0015, 0.0005, 0.0139],
        [0.0423, 0.0281, 0.1411],
        [0.1293, 0.0473, 0.2908],
        [0.2383, 0.0366, 0.3964],
        [0.3415, 0.0623, 0.4294],
        [0.4412, 0.0993, 0.4316],
        [0.5409, 0.1347, 0.4151],
        [0.6401, 0.1714, 0.3811],
        [0.7357, 0.2159, 0.3302],
        [0.8224, 0.2752, 0.2661],
        [0.8943, 0.3534, 0.1936],
        [0.947, 0.4492, 0.1153],
        [0.9784, 0.5579, 0.0349],
        [0.9879, 0.6753, 0.0653],
        [0.9746, 0.7977, 0.2063],
        [0.9476, 0.9174, 0.4107],
        [0.9884, 0.9984, 0.6449],
    ],
}
NEUTRAL_RGB = (0.55, 0.55, 0.58)  # hand links without a joint (forearm)


def colormap(x: np.ndarray | float, name: str = "viridis") -> np.ndarray:
    """RGB in [0, 1] of the normalised values ``x`` (clipped to [0, 1]); shape ``x.shape + (3,)``."""
    table = np.asarray(_CMAPS[name])
    x = np.clip(np.nan_to_num(np.asarray(x, dtype=float), nan=0.0), 0.0, 1.0)
    pos = x * (len(table) - 1)
    lo = np.floor(pos).astype(int).clip(0, len(table) - 2)
    frac = (pos - lo)[..., None]
    return table[lo] * (1.0 - frac) + table[lo + 1] * frac


@dataclass(frozen=True)
class GainScale:
    """A fixed mapping from a gain value to a colour.

    Attributes:
        quantity: ``stiffness``, ``damping`` or ``feedforward``.
        vmin, vmax: the values at the two ends of the colormap (clipped outside).
        log: map ``log10(value)`` linearly (values ≤ 0 take the bottom colour).
        cmap: one of ``viridis``, ``coolwarm``, ``inferno``.
        unit: SI unit, for the legend.
        symbol: short name, for the legend.
    """

    quantity: str
    vmin: float
    vmax: float
    log: bool
    cmap: str
    unit: str
    symbol: str

    def normalise(self, values) -> np.ndarray:
        """Values mapped to [0, 1] (clipped)."""
        v = np.asarray(values, dtype=float)
        if self.log:
            with np.errstate(divide="ignore", invalid="ignore"):
                lv = np.log10(np.where(v > 0, v, self.vmin))
            x = (lv - np.log10(self.vmin)) / (np.log10(self.vmax) - np.log10(self.vmin))
        else:
            x = (v - self.vmin) / (self.vmax - self.vmin)
        return np.clip(np.nan_to_num(x, nan=0.0), 0.0, 1.0)

    def colors(self, values) -> np.ndarray:
        """RGB in [0, 1] for each value; shape ``values.shape + (3,)``."""
        return colormap(self.normalise(values), self.cmap)

    def ticks(self, n: int = 3) -> list[float]:
        """``n`` legend tick values from vmin to vmax (geometric spacing for a log scale)."""
        if self.log:
            return list(np.geomspace(self.vmin, self.vmax, n))
        return list(np.linspace(self.vmin, self.vmax, n))

    def label(self) -> str:
        """Legend title, e.g. ``stiffness K_s [N m/rad], log scale``."""
        return f"{self.quantity} {self.symbol} [{self.unit}]" + (", log scale" if self.log else "")


#: The fixed ranges. Stiffness: the adaptive controller starts the fingers near 0.2-0.6 and
#: the wrist near 6-12 N m/rad, bounded by K_max ≤ 40 (fingers) -> 0.1..30 on a log scale.
GAIN_SCALES: dict[str, GainScale] = {
    "stiffness": GainScale("stiffness", 0.1, 30.0, True, "viridis", "N m/rad", "K_s"),
    "damping": GainScale("damping", 0.003, 3.0, True, "viridis", "N m s/rad", "K_d"),
    "feedforward": GainScale("feedforward", -0.05, 0.05, False, "coolwarm", "N m", "v"),
}


def gain_scale(quantity: str) -> GainScale:
    """The fixed :class:`GainScale` of ``quantity``."""
    if quantity not in GAIN_SCALES:
        raise InvalidParameterError(f"quantity must be one of {QUANTITIES}, got {quantity!r}")
    return GAIN_SCALES[quantity]


def force_color(force_n) -> np.ndarray:
    """RGB of contact-force magnitudes [N] on the fixed inferno map over [0, FORCE_MAX_N]."""
    x = np.clip(np.asarray(force_n, dtype=float) / FORCE_MAX_N, 0.0, 1.0)
    return colormap(0.25 + 0.75 * x, "inferno")  # skip the near-black bottom of inferno


def arrow_length(force_n) -> np.ndarray:
    """Arrow length [m] of a force magnitude [N]."""
    return np.minimum(np.abs(np.asarray(force_n, dtype=float)) * ARROW_M_PER_N, ARROW_MAX_M)


def rgb_to_hex(rgb) -> int:
    """0xRRGGBB of an RGB triple in [0, 1]."""
    r, g, b = (int(round(float(np.clip(c, 0, 1)) * 255)) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def quantise(rgb) -> tuple[float, float, float]:
    """RGB rounded to :data:`COLOR_LEVELS` levels (what the live viewer sends)."""
    q = np.round(np.clip(np.asarray(rgb, dtype=float), 0, 1) * (COLOR_LEVELS - 1)) / (COLOR_LEVELS - 1)
    return cast("tuple[float, float, float]", tuple(float(c) for c in q[:3]))


# --------------------------------------------------------------------------- geometry
def _tube_mesh(radius: float, half: float, caps: bool, n: int = 20, rings: int = 6):
    """Vertices and faces of a cylinder (flat ends) or capsule along z, centred."""
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
    circle = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    profile = []  # (radius, z) from bottom to top
    if caps:
        for k in range(rings + 1):
            a = -np.pi / 2 + (np.pi / 2) * k / rings
            profile.append((radius * np.cos(a), -half + radius * np.sin(a)))
        for k in range(rings + 1):
            a = (np.pi / 2) * k / rings
            profile.append((radius * np.cos(a), half + radius * np.sin(a)))
    else:
        profile = [
            (0.0, -half),
            (radius, -half),
            (radius, -half),
            (radius, half),
            (radius, half),
            (0.0, half),
        ]
    verts = np.array([[r * c[0], r * c[1], z] for r, z in profile for c in circle])
    faces = []
    for i in range(len(profile) - 1):
        for j in range(n):
            a, b = i * n + j, i * n + (j + 1) % n
            c, d = a + n, b + n
            faces += [[a, b, d], [a, d, c]]
    return verts, np.array(faces)


def _arrow_mesh(n: int = 12):
    """A unit-length arrow along +z (shaft + head), radius 1 (scaled by the caller)."""
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
    circle = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    profile = [(0.0, 0.0), (0.35, 0.0), (0.35, 0.72), (1.0, 0.72), (0.0, 1.0)]
    verts = np.array([[r * c[0], r * c[1], z] for r, z in profile for c in circle])
    faces = []
    for i in range(len(profile) - 1):
        for j in range(n):
            a, b = i * n + j, i * n + (j + 1) % n
            faces += [[a, b, b + n], [a, b + n, a + n]]
    return verts, np.array(faces)


def geom_geometry(model: mujoco.MjModel, g: int) -> tuple[mg.Geometry, str]:
    """The meshcat geometry of MuJoCo geom ``g`` (in the geom frame) and its kind name."""
    t, size = int(model.geom_type[g]), model.geom_size[g]
    G = mujoco.mjtGeom
    if t == G.mjGEOM_PLANE:
        sx = size[0] if size[0] > 0 else 1.0
        sy = size[1] if size[1] > 0 else 1.0
        return mg.Box([2 * sx, 2 * sy, 1e-3]), "plane"
    if t == G.mjGEOM_SPHERE:
        return mg.Sphere(float(size[0])), "sphere"
    if t == G.mjGEOM_CAPSULE:
        return mg.TriangularMeshGeometry(*_tube_mesh(float(size[0]), float(size[1]), True)), "capsule"
    if t == G.mjGEOM_ELLIPSOID:
        return mg.Ellipsoid(list(map(float, size[:3]))), "ellipsoid"
    if t == G.mjGEOM_CYLINDER:
        return mg.TriangularMeshGeometry(*_tube_mesh(float(size[0]), float(size[1]), False)), "cylinder"
    if t == G.mjGEOM_BOX:
        return mg.Box([2 * float(s) for s in size[:3]]), "box"
    if t == G.mjGEOM_MESH:
        m = int(model.geom_dataid[g])
        v0, nv = model.mesh_vertadr[m], model.mesh_vertnum[m]
        f0, nf = model.mesh_faceadr[m], model.mesh_facenum[m]
        return mg.TriangularMeshGeometry(model.mesh_vert[v0 : v0 + nv], model.mesh_face[f0 : f0 + nf]), "mesh"
    raise InvalidParameterError(f"geom {g} has type {t}, which the viewer does not draw")


def _material(rgb, opacity: float = 1.0) -> mg.MeshPhongMaterial:
    kw = {"opacity": float(opacity), "transparent": True} if opacity < 1.0 else {}
    return mg.MeshPhongMaterial(color=rgb_to_hex(rgb), shininess=30, **kw)


@dataclass
class GeomEntry:
    """One mirrored geom: its scene path, kind, body, role and (hand links) joint index."""

    geom: int
    path: str
    kind: str
    body: str
    role: str  # "hand", "object" or "scene"
    joint: int  # HandModel joint index that moves the link, -1 if none (or not a hand geom)
    rgba: tuple
    moving: bool


def _pose(pos, mat) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.asarray(mat).reshape(3, 3)
    T[:3, 3] = pos
    return T


class SceneLayout:
    """Which geoms to draw, where in the scene tree, and which joint colours each hand link.

    Pure bookkeeping over a MuJoCo model (no meshcat): ``entries`` lists every drawn geom.
    """

    def __init__(self, model: mujoco.MjModel, joint_names, object_names=(), hand_bodies=None):
        self.model = model
        names = list(joint_names)
        jid_to_hand = {}
        for k, n in enumerate(names):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)
            if j >= 0:
                jid_to_hand[j] = k
        if hand_bodies is None:  # a body is a hand link if it or an ancestor carries a hand joint
            hand_bodies = set()
            for b in range(model.nbody):
                a = b
                while a > 0:
                    j0, nj = model.body_jntadr[a], model.body_jntnum[a]
                    if any(j in jid_to_hand for j in range(j0, j0 + nj)) or model.body(a).name in names:
                        hand_bodies.add(b)
                        break
                    a = model.body_parentid[a]
            # the forearm (welded base of the hand) shares the hand's name prefix
            prefix = os.path.commonprefix(names)
            hand_bodies |= {
                b for b in range(1, model.nbody) if prefix and model.body(b).name.startswith(prefix)
            }
        hand_bodies = set(hand_bodies)
        object_bodies = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in object_names} - {-1}
        self.body_joint = np.full(model.nbody, -1, dtype=int)
        for b in range(model.nbody):
            a = b
            while a > 0 and self.body_joint[b] < 0:
                j0, nj = model.body_jntadr[a], model.body_jntnum[a]
                for j in range(j0, j0 + nj):
                    if j in jid_to_hand:
                        self.body_joint[b] = jid_to_hand[j]
                        break
                a = model.body_parentid[a]
        self.entries: list[GeomEntry] = []
        for g in range(model.ngeom):
            b = int(model.geom_bodyid[g])
            body = model.body(b).name or f"body{b}"
            role = "hand" if b in hand_bodies else "object" if b in object_bodies else "scene"
            gname = model.geom(g).name or f"geom{g}"
            moving = bool(model.body_weldid[b] != 0) or role == "object"
            try:
                _, kind = geom_geometry(model, g)
            except InvalidParameterError:
                continue
            self.entries.append(
                GeomEntry(
                    g,
                    f"{ROOT}/{role if role != 'object' else 'objects'}/{body}/{gname}",
                    kind,
                    body,
                    role,
                    int(self.body_joint[b]) if role == "hand" else -1,
                    tuple(map(float, model.geom_rgba[g])),
                    moving,
                )
            )
        self.hand_links = sorted({e.body for e in self.entries if e.role == "hand"})
        self.objects = sorted({e.body for e in self.entries if e.role == "object"})

    def link_joint(self, body: str) -> int:
        """HandModel joint index colouring link ``body`` (-1: none, drawn neutral)."""
        b = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
        return int(self.body_joint[b])

    def geom_poses(self, data: mujoco.MjData) -> np.ndarray:
        """World pose (n_entries, 4, 4) of every drawn geom, from ``geom_xpos`` / ``geom_xmat``."""
        idx = np.array([e.geom for e in self.entries], dtype=int)
        T = np.zeros((len(idx), 4, 4))
        T[:, :3, :3] = data.geom_xmat[idx].reshape(-1, 3, 3)
        T[:, :3, 3] = data.geom_xpos[idx]
        T[:, 3, 3] = 1.0
        return T

    def link_rgb(self, gains: np.ndarray | None, scale: GainScale) -> dict[str, tuple]:
        """Colour of every hand link for one gain vector (nv,) (neutral without a joint or gains)."""
        out = {}
        cols = scale.colors(gains) if gains is not None else None
        for body in self.hand_links:
            j = self.link_joint(body)
            out[body] = tuple(map(float, cols[j])) if (cols is not None and j >= 0) else NEUTRAL_RGB
        return out

    def centre(self, data: mujoco.MjData) -> np.ndarray:
        """A point to look at: the mean of the hand's and objects' geom positions [m]."""
        hand = [e.geom for e in self.entries if e.role == "hand"]
        obj = [e.geom for e in self.entries if e.role == "object"]
        if not hand:
            return data.geom_xpos[[e.geom for e in self.entries]].mean(axis=0)
        c = data.geom_xpos[hand].mean(axis=0)
        return 0.25 * c + 0.75 * data.geom_xpos[obj].mean(axis=0) if obj else c


def contact_arrow_pose(pos, force_on_object) -> tuple[np.ndarray, list[float]]:
    """Rigid pose (4x4) and scale (3,) of the unit arrow (+z) at ``pos`` along ``force_on_object``.

    The arrow's length is :func:`arrow_length` of the force magnitude; its radius 2.5 mm.
    """
    f = np.asarray(force_on_object, dtype=float)
    n = float(np.linalg.norm(f))
    z = f / n if n > 1e-12 else np.array([0.0, 0.0, 1.0])
    x = np.cross(z, [1.0, 0.0, 0.0])
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = x, y, z
    T[:3, 3] = pos
    return T, [0.0025, 0.0025, max(float(arrow_length(n)), 1e-6)]


# --------------------------------------------------------------------------- backends
class RecordingWindow:
    """A meshcat window without a server: keeps the scene like meshcat's server does.

    It stores the latest ``set_object`` / ``set_transform`` / ``set_property`` per path
    and the last ``set_animation``, and writes them into a self-contained HTML page
    (:meth:`get_scene`) with meshcat's JavaScript embedded, so it opens offline.
    """

    web_url = None
    server_proc = None

    def __init__(self):
        self.commands: dict[tuple, bytes] = {}
        self.animation: bytes | None = None
        self.html_extra = ""

    def send(self, command) -> None:  # noqa: D102
        data = command.lower()
        kind, path = data["type"], data.get("path", "")
        packed = umsgpack.packb(data)
        if kind == "set_object":
            for key in [k for k in self.commands if k[1] == path and k[0] == "set_property"]:
                del self.commands[key]
            self.commands.pop(("set_object", path, ""), None)
            self.commands[("set_object", path, "")] = packed
        elif kind == "set_transform":
            self.commands.pop(("set_transform", path, ""), None)
            self.commands[("set_transform", path, "")] = packed
        elif kind == "set_property":
            key = ("set_property", path, data["property"])
            self.commands.pop(key, None)
            self.commands[key] = packed
        elif kind == "set_animation":
            self.animation = packed
        elif kind == "delete":
            for key in [k for k in self.commands if k[1] == path or k[1].startswith(path + "/")]:
                del self.commands[key]

    def get_scene(self) -> str:
        """The recorded scene as a self-contained HTML page (see :func:`scene_html`)."""
        blobs = list(self.commands.values()) + ([self.animation] if self.animation else [])
        return scene_html(blobs, extra=self.html_extra)

    def close(self) -> None:  # noqa: D102
        pass


def _viewer_js() -> str:
    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


def scene_html(blobs: list[bytes], *, extra: str = "", title: str = "compliant_hand") -> str:
    """A standalone page: meshcat's viewer JS, the msgpack'd commands, an optional overlay.

    The commands are decoded and applied synchronously on load. If the page's URL has
    ``#t=SECONDS`` (or ``?t=``), the animation is paused at that time (used to take
    screenshots of given frames); otherwise it plays once.
    """
    cmds = json.dumps([base64.b64encode(b).decode("ascii") for b in blobs])
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{title}</title>
<style>body {{margin: 0; font-family: sans-serif; background: linear-gradient(#fafafa, #b4bccb);}}
#meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}</style>
</head><body>
<div id="meshcat-pane"></div>
<script>{_viewer_js()}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var COMMANDS = {cmds};
function b64bytes(s) {{ var bin = atob(s); var a = new Uint8Array(bin.length);
  for (var i = 0; i < bin.length; i++) a[i] = bin.charCodeAt(i); return a; }}
COMMANDS.forEach(function (c) {{ viewer.handle_command_bytearray(b64bytes(c)); }});
var pin = /[#&?]t=([0-9.eE+-]+)/.exec(location.hash + location.search);
if (pin && viewer.animator.actions.length) {{
  var an = viewer.animator, tp = parseFloat(pin[1]);
  an.play(); an.pause(); an.seek(tp); an.display_progress(tp);
}}
</script>
{extra}
</body></html>
"""


# --------------------------------------------------------------------------- viewer
class HandViewer:
    """Mirror of a task's MuJoCo scene in meshcat, with contacts and gain colours.

    Args:
        model: the MuJoCo model (``task.sim.model``).
        joint_names: HandModel joint order (the order of the gain vectors).
        object_names: the task's object bodies.
        vis: a :class:`meshcat.Visualizer`; use :meth:`serve` or :meth:`offline` to make one.
        quantity: which gain colours the links (``stiffness``, ``damping``, ``feedforward``).
    """

    def __init__(
        self,
        model,
        joint_names,
        object_names=(),
        *,
        vis: meshcat.Visualizer,
        quantity: str = "stiffness",
        hand_bodies=None,
    ):
        self.model = model
        self.layout = SceneLayout(model, joint_names, object_names, hand_bodies)
        self.vis = vis
        self.scale = gain_scale(quantity)
        self.paths: dict[str, str] = {}  # every path set -> what it holds
        self.link_colors: dict[str, tuple] = {}
        self._sent_colors: dict[str, tuple] = {}
        self._contacts_shown = 0
        self._built = False

    # ---- construction
    @classmethod
    def for_task(
        cls, task, *, vis=None, quantity: str = "stiffness", serve: bool = False, data=None, values=None
    ) -> HandViewer:
        """A viewer of ``task`` (offline unless ``serve`` or ``vis``).

        It is built at ``data`` (default: the task's current MuJoCo state) with link colours
        from ``values`` (per-joint ``quantity``; default none yet).
        """
        if vis is None:
            vis = start_server() if serve else meshcat.Visualizer(window=RecordingWindow())
        ids = {int(i) for i in task.hand_body_ids}
        viewer = cls(
            task.sim.model,
            task.hand.joint_names,
            task.spec.objects,
            vis=vis,
            quantity=quantity,
            hand_bodies=ids,
        )
        viewer.build(task.sim.data if data is None else data, values)
        return viewer

    @classmethod
    def offline(cls, model, joint_names, object_names=(), **kw) -> HandViewer:
        """A viewer recording into a :class:`RecordingWindow` (no server)."""
        return cls(model, joint_names, object_names, vis=meshcat.Visualizer(window=RecordingWindow()), **kw)

    @property
    def url(self) -> str | None:
        """The browser URL of the live server (None offline)."""
        return getattr(self.vis.window, "web_url", None)

    def _set(self, path: str, what: str, geometry=None, material=None, transform=None) -> None:
        node = self.vis[path]
        if geometry is not None:
            node.set_object(geometry, material)
        if transform is not None:
            node.set_transform(transform)
        self.paths[path] = what

    def build(self, data: mujoco.MjData, gains: np.ndarray | None = None) -> None:
        """Send every geom, the contact markers, the legend, the camera and the lighting."""
        lay = self.layout
        colors = lay.link_rgb(gains, self.scale)
        poses = lay.geom_poses(data)
        for e, T in zip(lay.entries, poses, strict=True):
            geom, _ = geom_geometry(self.model, e.geom)
            rgb = colors[e.body] if e.role == "hand" else e.rgba[:3]
            self._set(
                e.path, f"{e.role}:{e.kind}", geom, _material(rgb, 1.0 if e.role == "hand" else e.rgba[3]), T
            )
            if e.role == "hand":
                self._sent_colors[e.path] = quantise(rgb)
        self.link_colors = dict(colors)
        verts, faces = _arrow_mesh()
        for i in range(CONTACT_SLOTS):
            base = f"{ROOT}/contacts/c{i}"
            self._set(base + "/point", "contact:point", mg.Sphere(0.003), _material((0.1, 0.8, 0.2)))
            self._set(
                base + "/arrow",
                "contact:arrow",
                mg.TriangularMeshGeometry(verts, faces),
                _material(force_color(0.0)),
            )
            self.vis[base].set_property("visible", False)
            self.paths[base] = "contact"
        centre = lay.centre(data)
        self.centre = centre
        self.vis["/Grid"].set_property("visible", False)
        self.vis["/Axes"].set_property("visible", False)
        self.vis["/Background"].set_property("visible", False)  # the page's own background shows
        self.set_camera(centre, np.array([0.0, 0.0, 0.0]))
        self._legend(centre)
        self._built = True

    def set_camera(self, target, offset=None) -> None:
        """Orbit around ``target`` [m] from ``target + offset`` (default a 3/4 view from the palm side).

        meshcat's orbit controls always turn about the origin, so the task's subtree
        ``/meshcat/task`` is shifted by ``-target``; poses inside it stay the simulated ones.
        """
        T = np.eye(4)
        T[:3, 3] = -np.asarray(target, float)
        self.vis[ROOT].set_transform(T)
        off = (
            np.array([0.2, -0.26, 0.1]) if offset is None or not np.any(offset) else np.asarray(offset, float)
        )
        # meshcat's camera sits in a frame rotated +90 deg about x: local (a, b, c) = world (a, -c, b)
        self.vis["/Cameras/default/rotated/<object>"].set_property("position", [off[0], off[2], -off[1]])
        self.camera = (np.asarray(target, float), off)

    def _legend(self, centre) -> None:
        png = legend_png(self.scale)
        if png is None:
            return
        tex = mg.ImageTexture(image=mg.PngImage(png))
        mat = mg.MeshBasicMaterial(map=tex, transparent=True)
        T = np.eye(4)
        T[:3, 3] = np.asarray(centre) + np.array([0.12, 0.0, 0.12])
        self._set(f"{ROOT}/legend", "legend", mg.Box([0.12, 1e-4, 0.03]), mat, T)

    def set_quantity(self, quantity: str) -> None:
        """Switch which gain colours the links (takes effect at the next :meth:`update`)."""
        self.scale = gain_scale(quantity)
        self._sent_colors.clear()
        if self._built:
            self._legend(self.centre)

    # ---- per frame
    def update(
        self, data: mujoco.MjData, gains: dict[str, np.ndarray] | np.ndarray | None = None, contacts=()
    ) -> None:
        """Move every moving geom to its pose in ``data``, recolour links, draw contacts.

        Args:
            data: the MuJoCo data after the step.
            gains: ``{"stiffness": (nv,), "damping": ..., "feedforward": ...}`` (e.g. a
                ControlOutput's fields) or directly the vector of the shown quantity.
            contacts: ``task.hand_object_contacts()`` tuples (hand body, other body,
                position (3,), normal force [N], force on the hand (3,)).
        """
        lay = self.layout
        vec = gains.get(self.scale.quantity) if isinstance(gains, dict) else gains
        colors = (
            lay.link_rgb(None if vec is None else np.asarray(vec), self.scale) if vec is not None else None
        )
        poses = lay.geom_poses(data)
        for e, T in zip(lay.entries, poses, strict=True):
            if e.moving:
                self.vis[e.path].set_transform(T)
            if colors is not None and e.role == "hand":
                q = quantise(colors[e.body])
                if self._sent_colors.get(e.path) != q:
                    geom, _ = geom_geometry(self.model, e.geom)
                    self.vis[e.path].set_object(geom, _material(q))
                    self._sent_colors[e.path] = q
        if colors is not None:
            self.link_colors = dict(colors)
        self.draw_contacts(contacts)

    def draw_contacts(self, contacts) -> None:
        """Show up to :data:`CONTACT_SLOTS` contacts (point + arrow of the force on the object)."""
        n = min(len(contacts), CONTACT_SLOTS)
        for i in range(n):
            c = contacts[i]
            pos, fn = np.asarray(c[2], float), float(c[3])
            f_obj = -np.asarray(c[4], float) if len(c) > 4 else np.array([0.0, 0.0, fn])
            base = f"{ROOT}/contacts/c{i}"
            T = np.eye(4)
            T[:3, 3] = pos
            self.vis[base + "/point"].set_transform(T)
            T_arrow, scale = contact_arrow_pose(pos, f_obj)
            self.vis[base + "/arrow"].set_transform(T_arrow @ np.diag([*scale, 1.0]))
            if i >= self._contacts_shown:
                self.vis[base].set_property("visible", True)
        for i in range(n, self._contacts_shown):
            self.vis[f"{ROOT}/contacts/c{i}"].set_property("visible", False)
        self._contacts_shown = n

    def static_html(self) -> str:
        """The current scene as standalone HTML (offline viewers only)."""
        return self.vis.static_html()


def start_server() -> meshcat.Visualizer:
    """Start meshcat's server (bound to 127.0.0.1 by meshcat) and print its URL."""
    vis = meshcat.Visualizer()
    url = vis.url()
    if "127.0.0.1" not in url and "localhost" not in url:  # pragma: no cover - meshcat's default
        raise RuntimeError(f"meshcat server is not bound to the loopback interface: {url}")
    print(f"meshcat viewer: {url}", flush=True)
    return vis


def legend_png(scale: GainScale, width: int = 480, height: int = 120) -> bytes | None:
    """A PNG colour bar of ``scale`` with its title and tick labels (None without matplotlib)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.figure import Figure
    except ImportError:  # pragma: no cover - matplotlib is part of the viz extra
        return None
    fig = Figure(figsize=(width / 100, height / 100), dpi=100)
    ax = fig.add_axes((0.05, 0.45, 0.9, 0.3))
    x = np.linspace(0, 1, 256)
    ax.imshow(colormap(x, scale.cmap)[None], aspect="auto", extent=(0, 1, 0, 1))
    ticks = scale.ticks(3)
    ax.set_xticks(scale.normalise(ticks))
    ax.set_xticklabels([f"{t:.3g}" for t in ticks])
    ax.set_yticks([])
    ax.set_title(scale.label(), fontsize=10)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def legend_html(scale: GainScale, extra_lines: Sequence[str] = ()) -> str:
    """An HTML overlay: colour bar of ``scale`` (CSS gradient), ticks, title; bottom-left."""
    stops = ", ".join(
        f"rgb({int(r * 255)},{int(g * 255)},{int(b * 255)}) {100 * k / 16:.1f}%"
        for k, (r, g, b) in enumerate(colormap(np.linspace(0, 1, 17), scale.cmap))
    )
    ticks = scale.ticks(3)
    labels = "".join(
        f'<span style="position:absolute;left:{100 * x:.1f}%;transform:translateX(-50%)">{t:.3g}</span>'
        for t, x in zip(ticks, scale.normalise(ticks), strict=True)
    )
    lines = "".join(f"<div>{s}</div>" for s in extra_lines)
    return f"""<div id="legend" style="position:absolute;left:16px;bottom:16px;width:300px;
padding:8px 14px 22px;
background:rgba(255,255,255,0.85);border-radius:6px;font-size:13px;color:#222">
<div style="margin-bottom:4px"><b>{scale.label()}</b></div>
<div style="height:16px;background:linear-gradient(to right, {stops})"></div>
<div style="position:relative;height:14px;margin-top:2px">{labels}</div>{lines}
<div id="clock" style="margin-top:6px"></div></div>
<script>setInterval(function () {{ var a = viewer.animator; if (a.actions.length)
  document.getElementById("clock").textContent = "t = " + a.actions[0].time.toFixed(2) + " s";
}}, 100);</script>"""
