"""Contact sheets: a task rendered offscreen by MuJoCo, 3 views × 4 key instants, as one PNG.

One episode is run (any controller, the scripted source, one seed); at each key instant
an observer renders the plant's own state from three fixed views with

* the hand's links coloured per finger (:data:`FINGER_RGBA`, palm grey),
* every hand contact as a dot, green on an object, red on scenery (supports, frames),
* the force the hand exerts there as an arrow ending at the contact point
  (:data:`ARROW_M_PER_N`, at least 6 mm, capped),

and the tiles are composed (Pillow) into a grid with the time, the phase and the summed
object / scenery force written on each column. ``MUJOCO_GL=egl`` (or ``osmesa``) renders
without a display.

Key instants (:func:`key_instants`) come from the scenario, not its name: key poses, the
scripted events (before the release, support down) and the end.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from compliant_hand.hooks import Observer

#: finger label -> RGBA of its links in the sheet.
FINGER_RGBA = {
    "TH": (0.90, 0.25, 0.20, 1.0),
    "FF": (0.20, 0.50, 0.90, 1.0),
    "MF": (0.95, 0.70, 0.15, 1.0),
    "RF": (0.60, 0.35, 0.80, 1.0),
    "LF": (0.15, 0.70, 0.65, 1.0),
    "palm": (0.70, 0.70, 0.72, 1.0),
}
BACKGROUND = (236, 236, 240)
OBJECT_RGBA = (0.10, 0.85, 0.10, 1.0)
SCENERY_RGBA = (1.00, 0.05, 0.05, 1.0)
#: [m/N] arrow length per newton of contact force, and the longest arrow [m].
ARROW_M_PER_N = 0.008
ARROW_MAX_M = 0.05
#: (name, direction from the camera to the look-at point, image up) in the world (= hand base) frame.
VIEWS: tuple[tuple[str, tuple[float, float, float], tuple[float, float, float]], ...] = (
    ("radial side", (-1.0, 0.15, -0.25), (0.0, 1.0, 0.0)),
    ("ulnar side", (1.0, 0.15, -0.25), (0.0, 1.0, 0.0)),
    ("from below", (0.2, 1.0, -0.35), (0.0, 0.0, 1.0)),
)


def finger_of_body(name: str) -> str:
    """Finger label of a hand link name (``rh_ffdistal`` -> ``FF``), ``palm`` for the rest."""
    stem = name.split("_", 1)[-1]
    label = stem[:2].upper()
    return label if label in FINGER_RGBA and label != "PA" else "palm"


def key_instants(spec, n: int = 4) -> list[float]:
    """``n`` instants that show a task's phases [s].

    With scripted events (a support lowered): halfway between the middle key pose and the
    next one while the hand closes, just before the release, when the support is down, and
    the end. Without: the last ``n - 1`` key poses (when each is reached) and the end,
    midpoints filling in when there are fewer.
    """
    end = spec.duration - 0.011
    poses = sorted({k.t for k in spec.keyframes if 0.0 < k.t < end})
    if spec.events:
        first = min(e.t for e in spec.events)
        before = [t for t in poses if t < first - 0.1] or [0.5 * first]
        m = (len(before) - 1) // 2  # between the middle key pose and the next: the hand closing
        closing = 0.5 * (before[m] + before[m + 1]) if m + 1 < len(before) else before[m]
        chosen = [closing, first - 0.05, max(e.end for e in spec.events) + 0.01, end]
        return sorted(chosen)[-n:]
    chosen = sorted({*poses[-(n - 1) :], end}) if n > 1 else [end]
    while len(chosen) < n:  # too few distinct keyframes: add midpoints
        gaps = np.diff([0.0, *chosen])
        k = int(np.argmax(gaps))
        chosen = sorted({*chosen, ([0.0, *chosen][k] + chosen[k]) / 2})
    return chosen


@dataclass
class Frame:
    """One rendered key instant: time, the tiles (one per view), the summed forces."""

    t: float
    tiles: list[np.ndarray]
    object_force: float
    scenery_force: float
    fingers_on_object: list[str]


class SheetRecorder(Observer):
    """An episode observer that renders the key instants as they pass.

    Args:
        instants: the times to render [s] (the nearest logged sample at or after each).
        size: tile (width, height) in pixels.
    """

    def __init__(self, instants: Sequence[float], size: tuple[int, int] = (300, 225)):
        self.instants = sorted(instants)
        self.size = size
        self.frames: list[Frame] = []
        self._renderer: Any = None

    def start(self, task) -> None:  # noqa: D102
        import mujoco

        self._model = _coloured_copy(task)
        self._task = task
        self._next = 0
        self.frames = []
        w, h = self.size
        self._renderer = mujoco.Renderer(self._model, height=h, width=w)
        self._option = mujoco.MjvOption()
        self._is_object = task.is_object
        self._centre = view_centre(task)

    def sample(self, t, task, out, contacts) -> None:  # noqa: D102
        if self._next >= len(self.instants) or t + 1e-9 < self.instants[self._next]:
            return
        self._next += 1
        data = task.sim.data
        tiles = [self._render(data, contacts, view) for view in VIEWS]
        on_obj = [c for c in contacts if self._is_object[c.body2_id]]
        scenery = [c for c in contacts if not self._is_object[c.body2_id]]
        fingers = sorted({finger_of_body(c.body1) for c in on_obj})
        self.frames.append(
            Frame(
                t,
                tiles,
                float(sum(c.normal_force for c in on_obj)),
                float(sum(c.normal_force for c in scenery)),
                fingers,
            )
        )

    def end(self, log) -> None:  # noqa: D102
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _render(self, data, contacts, view) -> np.ndarray:
        import mujoco

        r = self._renderer
        r.update_scene(data, scene_option=self._option)
        scene = r.scene
        for c in contacts:
            rgba = OBJECT_RGBA if self._is_object[c.body2_id] else SCENERY_RGBA
            _add_sphere(scene, c.position, 0.005, rgba)
            force = np.asarray(c.force)
            length = min(ARROW_MAX_M, ARROW_M_PER_N * float(np.linalg.norm(force)))
            if length > 1e-3:  # the push, ending at the contact point (outside what is pushed)
                tail = c.position - force / np.linalg.norm(force) * max(length, 0.006)
                _add_arrow(scene, tail, c.position, rgba)
        _, direction, up = view
        d = np.asarray(direction, float)
        d /= np.linalg.norm(d)
        u = np.asarray(up, float)
        u = u - (u @ d) * d
        u /= np.linalg.norm(u)
        distance = 0.30
        for cam in scene.camera:
            cam.pos[:] = self._centre - d * distance
            cam.forward[:] = d
            cam.up[:] = u
        del mujoco
        img = r.render().copy()
        img[(img == 0).all(axis=2)] = BACKGROUND  # no skybox: paint the empty background
        return img


def view_centre(task) -> np.ndarray:
    """Where the views look: halfway between the objects' geoms and the demonstrator's fingertips.

    The fingertips are taken at the key pose with the most fingertip targets (the hand
    placed at q_ref there, MuJoCo forward kinematics on a private copy of the data).
    """
    import mujoco

    model, data = task.sim.model, task.sim.data
    geoms = np.flatnonzero(task.is_object[model.geom_bodyid])
    objects = data.geom_xpos[geoms].mean(axis=0) if geoms.size else data.xpos[task.object_ids[0]]
    frames = [k for k in task.spec.keyframes if k.tips]
    if not frames:
        return objects.copy()
    key = max(frames, key=lambda k: (len(k.tips), k.t))
    scratch = mujoco.MjData(model)
    scratch.qpos[:] = data.qpos
    scratch.qpos[task.sim.joint_map.qpos_index] = task.reference(key.t)
    mujoco.mj_kinematics(model, scratch)
    tips = scratch.xpos[list(task.finger_bodies.values())].mean(axis=0)
    return 0.5 * (objects + tips)


def _coloured_copy(task):
    """A copy of the task's model whose hand geoms carry their finger's colour."""
    import copy

    model = copy.copy(task.sim.model)
    names = [model.body(i).name for i in range(model.nbody)]
    hand = set(task.hand_body_ids.tolist())
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        if b in hand:  # slightly see-through: the contact dots inside a fingertip show
            model.geom_rgba[g] = FINGER_RGBA[finger_of_body(names[b])]
            model.geom_rgba[g, 3] = 0.7
            model.geom_matid[g] = -1
        elif model.geom_matid[g] >= 0:  # see-through objects and scenery: contacts stay visible
            model.geom_rgba[g] = model.mat_rgba[model.geom_matid[g]]
            model.geom_matid[g] = -1
            model.geom_rgba[g, 3] = 0.55 if task.is_object[b] else 0.4
        else:
            model.geom_rgba[g, 3] = min(model.geom_rgba[g, 3], 0.55)
    model.vis.headlight.ambient[:] = 0.35
    model.vis.headlight.diffuse[:] = 0.65
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, 640)
    model.vis.global_.offheight = max(model.vis.global_.offheight, 480)
    return model


def _add_geom(scene, kind, size, pos, rgba):
    """Initialise the scene's next free geom (a decoration); None when the scene is full."""
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return None
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(g, kind, size, pos, np.eye(3).ravel(), np.asarray(rgba, np.float32))
    scene.ngeom += 1
    return g


def _add_sphere(scene, pos, radius, rgba) -> None:
    import mujoco

    _add_geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, np.full(3, radius), np.asarray(pos, float), rgba)


def _add_arrow(scene, start, end, rgba) -> None:
    import mujoco

    g = _add_geom(scene, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), rgba)
    if g is not None:
        mujoco.mjv_connector(
            g, mujoco.mjtGeom.mjGEOM_ARROW, 0.003, np.asarray(start, float), np.asarray(end, float)
        )


def compose(title: str, frames: Sequence[Frame], phases: Sequence[str] = ()) -> object:
    """The sheet as a Pillow image: a title row, one column per key instant, one row per view."""
    from PIL import Image, ImageDraw

    if not frames:
        raise ValueError("no frames to compose (the episode ended before the first key instant)")
    h, w = frames[0].tiles[0].shape[:2]
    top, left, caption = 34, 82, 30
    sheet = Image.new("RGB", (left + w * len(frames), top + caption + h * len(VIEWS) + 22), "white")
    draw = ImageDraw.Draw(sheet)
    draw.text((6, 6), title, fill="black")
    for j, fr in enumerate(frames):
        x = left + j * w
        phase = phases[j] if j < len(phases) else ""
        draw.text((x + 4, top - 12), f"t = {fr.t:.2f} s {phase}", fill="black")
        fingers = ",".join(fr.fingers_on_object) or "-"
        draw.text(
            (x + 4, top + 2),
            f"on object: {fingers}\nF obj {fr.object_force:.1f} N  scenery {fr.scenery_force:.1f} N",
            fill="black",
        )
        for i, tile in enumerate(fr.tiles):
            sheet.paste(Image.fromarray(tile), (x, top + caption + i * h))
    for i, (name, _, _) in enumerate(VIEWS):
        draw.text((4, top + caption + i * h + h // 2), name, fill="black")
    legend_y = top + caption + h * len(VIEWS) + 4
    x = 6
    for label, rgba in [
        *FINGER_RGBA.items(),
        ("object contact", OBJECT_RGBA),
        ("scenery contact", SCENERY_RGBA),
    ]:
        colour = tuple(int(255 * c) for c in rgba[:3])
        draw.rectangle((x, legend_y + 2, x + 10, legend_y + 12), fill=colour)
        draw.text((x + 14, legend_y + 1), label, fill="black")
        x += 24 + 7 * len(label)
    return sheet


def render_sheet(
    task_name: str,
    out: str | Path,
    *,
    controller: str = "adaptive",
    seed: int = 0,
    instants: Sequence[float] | None = None,
    size: tuple[int, int] = (300, 225),
    colors: int = 96,
) -> Path:
    """Run one episode of ``task_name`` and write its contact sheet to ``out`` (PNG).

    Args:
        task_name: a registered task or a scenario YAML path.
        out: the PNG file to write.
        controller: ``adaptive``, ``fixed`` or ``position`` (the campaign configs).
        seed: the trial seed of the scripted source.
        instants: the key instants [s] (default :func:`key_instants`).
        size: tile (width, height) [px].
        colors: palette size of the written PNG (smaller files); 0 keeps full colour.

    Returns:
        The path written.
    """
    os.environ.setdefault("MUJOCO_GL", "egl")
    from compliant_hand.controllers.registry import controller_config, from_config
    from compliant_hand.rollout import run_episode
    from compliant_hand.scenarios import make_task

    task = make_task(task_name)
    instants = list(instants) if instants is not None else key_instants(task.spec)
    recorder = SheetRecorder(instants, size)
    ctrl = from_config(controller, task.hand, controller_config(controller))
    log = run_episode(task, ctrl, seed=seed, observers=[recorder])
    m = log.metrics
    kind = task.spec.success["kind"]
    title = (
        f"{task.spec.name} v{task.spec.version} - {controller}, seed {seed}: "
        f"success {m.get('success', 0):.0f}, "
        f"object F max {m.get('object_force_max', float('nan')):.1f} N, "
        f"scenery F max {m.get('scenery_force_max', float('nan')):.1f} N ({kind})"
    )
    sheet = compose(title, recorder.frames, _phases(task.spec, [f.t for f in recorder.frames]))
    if colors:
        sheet = sheet.quantize(colors=colors, method=2, dither=0)  # type: ignore[attr-defined]
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(out, optimize=True)  # type: ignore[attr-defined]
    return out


def _phases(spec, times: Sequence[float]) -> list[str]:
    """A short phase name per time: before/while/after each event, else the keyframe index."""
    names = []
    for t in times:
        label = ""
        for e in spec.events:
            end = e.t + getattr(e, "duration", 0.0)
            label = "(before release)" if t < e.t else ("(lowering)" if t < end else "(after release)")
        if not spec.events:
            k = sum(1 for f in spec.keyframes if f.t <= t + 1e-9) - 1
            label = f"(key pose {k})"
        names.append(label)
    return names
