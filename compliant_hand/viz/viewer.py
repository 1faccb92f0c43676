"""meshcat viewer of a Task: the MuJoCo scene's geoms, contacts and the gains on the hand.

What is drawn
-------------
* Every geom of the task's MuJoCo model (hand links, task objects, supports, the
  world), mirrored at its simulated pose (``data.geom_xpos`` / ``data.geom_xmat``):
  boxes, spheres, capsules, cylinders, ellipsoids, planes and meshes. Paths are
  ``/meshcat/task/{hand,objects,scene}/<body>/<geom>``.
* Contact points (small spheres) and the contact force on the object as arrows,
  length :data:`~compliant_hand.viz.colors.ARROW_M_PER_N` per newton (capped at
  :data:`~compliant_hand.viz.colors.ARROW_MAX_M`), coloured by magnitude on the fixed
  ``inferno`` map over [0, :data:`~compliant_hand.viz.colors.FORCE_MAX_N`] N.
* Each hand link is coloured by the current value of *its joint* (the MuJoCo joint
  that moves the link, or the nearest moving ancestor) of one gain, switchable
  between ``stiffness`` (K_s), ``damping`` (K_d) and ``feedforward`` (v), on a FIXED
  colormap and range (:data:`~compliant_hand.viz.colors.GAIN_SCALES`): it never
  rescales to the data, so a colour means the same value in every frame and every
  episode. A legend (a textured colour bar with the quantity, unit and range) is placed
  in the scene.

This module holds the scene bookkeeping (:class:`SceneLayout`, pure MuJoCo) and the
viewer (:class:`HandViewer`); the colours are in :mod:`compliant_hand.viz.colors`, the
meshes and materials in :mod:`compliant_hand.viz.meshes`, the offline window, the HTML
page and the legends in :mod:`compliant_hand.viz.html`.
:attr:`HandViewer.link_colors` records the colour last sent for each link and
:attr:`HandViewer.paths` every scene path the viewer set.

:class:`HandViewer` is an episode observer (:class:`compliant_hand.hooks.Observer`): pass
it to the episode loop and it builds the scene at the start and follows every
``every``-th logged sample.

Server: :meth:`HandViewer.for_task` with ``serve=True`` (or :func:`start_server`) starts
the server of :mod:`compliant_hand.viz.server`: web and ZMQ sockets on 127.0.0.1 only
(meshcat's own server puts its web socket on every interface); the URL is printed.
:meth:`HandViewer.offline` records the same commands without any server (used for the
static HTML export of :mod:`compliant_hand.viz.replay` and the tests).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import meshcat
import meshcat.geometry as mg
import mujoco
import numpy as np

from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.hooks import Observer
from compliant_hand.viz.colors import NEUTRAL_RGB, GainScale, force_color, gain_scale, quantise
from compliant_hand.viz.html import RecordingWindow, legend_png
from compliant_hand.viz.meshes import arrow_mesh, contact_arrow_pose, geom_geometry, material
from compliant_hand.viz.server import LOOPBACK, start_server

if TYPE_CHECKING:
    from compliant_hand.controllers import ControlOutput
    from compliant_hand.results import EpisodeLog
    from compliant_hand.sim import Contact

#: Root of the task's subtree in the meshcat scene.
ROOT = "/meshcat/task"
#: Contact markers kept in the scene (extra contacts are not drawn).
CONTACT_SLOTS = 24


@dataclass
class GeomEntry:
    """One mirrored geom: its scene path, kind, body, role and (hand links) joint index.

    ``rgba`` is the MuJoCo geom colour (RGBA in [0, 1]); ``moving`` says whether its pose
    changes (not welded to the world, or a task object).
    """

    geom: int
    path: str
    kind: str
    body: str
    role: str  # "hand", "object" or "scene"
    joint: int  # HandModel joint index that moves the link, -1 if none (or not a hand geom)
    rgba: tuple
    moving: bool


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


class HandViewer(Observer):
    """Mirror of a task's MuJoCo scene in meshcat, with contacts and gain colours.

    Also an episode observer (:class:`compliant_hand.hooks.Observer`): :meth:`start` builds
    the scene at the reset state, :meth:`sample` calls :meth:`update` every ``every``-th
    logged sample with the controller's gains and the contacts.

    Args:
        model: the MuJoCo model (``task.sim.model``).
        joint_names: HandModel joint order (the order of the gain vectors).
        object_names: the task's object bodies.
        vis: a :class:`meshcat.Visualizer`; use :meth:`for_task` or :meth:`offline` to make one.
        quantity: which gain colours the links (``stiffness``, ``damping``, ``feedforward``).
        hand_bodies: MuJoCo body ids of the hand (default: found from ``joint_names``).
        every: as an observer, logged samples per viewer update (1: every sample; the
            default 4 is 25 Hz at the 100 Hz log rate).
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
        every: int = 4,
    ):
        if int(every) < 1:
            raise InvalidParameterError(f"every must be a positive number of samples, got {every!r}")
        self.model = model
        self.layout = SceneLayout(model, joint_names, object_names, hand_bodies)
        self.vis = vis
        self.scale = gain_scale(quantity)
        self.every = int(every)
        self.paths: dict[str, str] = {}  # every path set -> what it holds
        self.link_colors: dict[str, tuple] = {}
        self._samples = 0  # samples seen as an observer since start()
        self._sent_colors: dict[str, tuple] = {}
        self._contacts_shown = 0
        self._built = False

    # ---- construction
    @classmethod
    def for_task(
        cls,
        task,
        *,
        vis=None,
        quantity: str = "stiffness",
        serve: bool = False,
        data=None,
        values=None,
        every: int = 4,
        host: str = LOOPBACK,
    ) -> HandViewer:
        """A viewer of ``task`` (offline unless ``serve`` or ``vis``; a server listens on ``host``).

        It is built at ``data`` (default: the task's current MuJoCo state) with link colours
        from ``values`` (per-joint ``quantity``; default none yet). ``every``: see the class.
        """
        if vis is None:
            vis = start_server(host) if serve else meshcat.Visualizer(window=RecordingWindow())
        ids = {int(i) for i in task.hand_body_ids}
        viewer = cls(
            task.sim.model,
            task.hand.joint_names,
            task.spec.objects,
            vis=vis,
            quantity=quantity,
            hand_bodies=ids,
            every=every,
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

    def _set(self, path: str, what: str, geometry=None, mat=None, transform=None) -> None:
        node = self.vis[path]
        if geometry is not None:
            node.set_object(geometry, mat)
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
                e.path, f"{e.role}:{e.kind}", geom, material(rgb, 1.0 if e.role == "hand" else e.rgba[3]), T
            )
            if e.role == "hand":
                self._sent_colors[e.path] = quantise(rgb)
        self.link_colors = dict(colors)
        verts, faces = arrow_mesh()
        for i in range(CONTACT_SLOTS):
            base = f"{ROOT}/contacts/c{i}"
            self._set(base + "/point", "contact:point", mg.Sphere(0.003), material((0.1, 0.8, 0.2)))
            self._set(
                base + "/arrow",
                "contact:arrow",
                mg.TriangularMeshGeometry(verts, faces),
                material(force_color(0.0)),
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
        self,
        data: mujoco.MjData,
        gains: dict[str, np.ndarray] | np.ndarray | None = None,
        contacts: Sequence[Contact] = (),
    ) -> None:
        """Move every moving geom to its pose in ``data``, recolour links, draw contacts.

        Args:
            data: the MuJoCo data after the step.
            gains: ``{"stiffness": (nv,), "damping": ..., "feedforward": ...}`` (e.g. a
                ControlOutput's fields) or directly the vector of the shown quantity.
            contacts: :class:`~compliant_hand.sim.Contact` records, hand link first
                (``task.hand_object_contacts()``): an arrow along ``force`` (the force on
                the touched body [N]) at ``position`` [m].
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
                    self.vis[e.path].set_object(geom, material(q))
                    self._sent_colors[e.path] = q
        if colors is not None:
            self.link_colors = dict(colors)
        self.draw_contacts(contacts)

    def draw_contacts(self, contacts: Sequence[Contact]) -> None:
        """Show up to :data:`CONTACT_SLOTS` contacts (point + arrow of the force on the object).

        Each :class:`~compliant_hand.sim.Contact` gets a point at ``position`` [m] and an
        arrow along ``force``, the force [N] the hand exerts on the touched body (world frame).
        """
        n = min(len(contacts), CONTACT_SLOTS)
        for i in range(n):
            c = contacts[i]
            pos, f_obj = np.asarray(c.position, float), np.asarray(c.force, float)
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

    # ---- as an episode observer
    def start(self, task) -> None:
        """The episode starts (``task`` just reset): show the scene at the task's current state.

        The first time it builds the scene; later episodes move it to the reset pose and
        hide the contacts. The sample count restarts, so the first sample is drawn.
        """
        self._samples = 0
        if self._built:
            self.update(task.sim.data)
        else:
            self.build(task.sim.data)

    def sample(self, t: float, task, out: ControlOutput, contacts: Sequence[Contact]) -> None:
        """One logged sample at ``t`` [s]: every ``every``-th one (the first included) is drawn.

        Poses come from ``task.sim.data`` (the plant after the step), link colours from
        ``out.stiffness`` [N m/rad], ``out.damping`` [N m s/rad] or ``out.feedforward`` [N m],
        arrows from ``contacts``.
        """
        if self._samples % self.every == 0:
            gains = {"stiffness": out.stiffness, "damping": out.damping, "feedforward": out.feedforward}
            self.update(task.sim.data, gains, contacts)
        self._samples += 1

    def end(self, log: EpisodeLog) -> None:
        """The episode ended: nothing to flush (meshcat sends every command at once)."""

    def static_html(self) -> str:
        """The current scene as standalone HTML (offline viewers only)."""
        return self.vis.static_html()


__all__ = ["CONTACT_SLOTS", "ROOT", "GeomEntry", "HandViewer", "SceneLayout", "start_server"]
