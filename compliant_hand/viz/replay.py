"""Replays of an episode log: a meshcat animation (time slider) and a static HTML export.

The scene of every animation frame is rebuilt from the log: the hand joints from ``q``,
the task joint (door hinge, cap) from ``task_joint``, free objects from ``objects``,
then MuJoCo's forward kinematics gives each geom's pose. Link colours follow the logged
gain of each link's joint on the fixed scale of :mod:`compliant_hand.viz.colors`;
contacts are drawn from ``contact_*`` with the viewer's arrows: along the force on the
touched body (:attr:`compliant_hand.sim.Contact.force`), which is ``-contact_fvec`` as
the log keeps the force on the hand link; logs without ``contact_fvec`` get an arrow
from the contact point towards the touched body's centre, length by the logged normal
force.

The HTML file embeds meshcat's JavaScript and the whole animation: it opens offline.
``OUT.html#t=2.5`` opens it paused at t = 2.5 s (what the browser test and the README
screenshot use); without it the animation plays once and the time slider is under
"Open Controls" → Animations.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import meshcat
import meshcat.animation as ma
import mujoco
import numpy as np

from compliant_hand.exceptions import CompliantHandError
from compliant_hand.io import atomic_write_text
from compliant_hand.results import EpisodeLog
from compliant_hand.viz.colors import force_color
from compliant_hand.viz.html import legend_html
from compliant_hand.viz.meshes import contact_arrow_pose
from compliant_hand.viz.server import LOOPBACK
from compliant_hand.viz.viewer import CONTACT_SLOTS, ROOT, HandViewer, start_server

DEFAULT_FPS = 25.0  # animation frames per second (the log is at 100 Hz)


@dataclass
class Replay:
    """An animation built from a log: the viewer holding it and what each frame shows."""

    viewer: HandViewer
    animation: ma.Animation
    times: np.ndarray  # animation frame times [s]
    samples: np.ndarray  # log sample index of each frame
    link_colors: list[dict] = field(default_factory=list)  # per frame: link -> RGB


def task_for(log: EpisodeLog):
    """The task an episode was recorded on (by the name in its metadata)."""
    from compliant_hand.scenarios import make_task

    name = log.meta.get("task", {}).get("name")
    if not name:
        raise CompliantHandError("the episode has no task name in its metadata; pass task=")
    return make_task(name, coupling=log.meta.get("coupling", "none"))


def _set_state(task, log: EpisodeLog, i: int) -> mujoco.MjData:
    sim, a = task.sim, log.arrays
    model, data = sim.model, sim.data
    qpos = model.qpos0.copy()
    qpos[sim.joint_map.qpos_index] = a["q"][i]
    joint = task.spec.success.get("joint")
    if joint and "task_joint" in a:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        if jid >= 0:
            qpos[model.jnt_qposadr[jid]] = a["task_joint"][i]
    for k, body in enumerate(task.object_ids):
        j0, nj = model.body_jntadr[body], model.body_jntnum[body]
        if nj == 1 and model.jnt_type[j0] == mujoco.mjtJoint.mjJNT_FREE and "objects" in a:
            adr = model.jnt_qposadr[j0]
            qpos[adr : adr + 7] = a["objects"][i, k]
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return data


def force_on_object(arrays, row: int, data: mujoco.MjData) -> np.ndarray:
    """The force [N] the hand exerted on the touched body at contact row ``row`` (world frame).

    That is :attr:`compliant_hand.sim.Contact.force`; the log's ``contact_fvec`` holds the
    force on the hand link, so this is its negative. A log without ``contact_fvec`` gives
    the logged normal force ``contact_force`` [N] along the line from the contact point to
    the centre of the touched body ``contact_other`` (posed in ``data``).
    """
    pos = np.asarray(arrays["contact_pos"][row], float)
    if "contact_fvec" in arrays:
        return -np.asarray(arrays["contact_fvec"][row], float)
    fn = float(arrays["contact_force"][row])
    centre = data.xpos[int(arrays["contact_other"][row])] if "contact_other" in arrays else pos
    d = centre - pos
    return fn * d / max(np.linalg.norm(d), 1e-9)


def build_replay(
    log: EpisodeLog,
    task=None,
    *,
    quantity: str = "stiffness",
    fps: float = DEFAULT_FPS,
    vis: meshcat.Visualizer | None = None,
) -> Replay:
    """Send the scene (at the first frame) and the animation of ``log`` to a viewer.

    Args:
        log: the episode.
        task: its task (default: made from the log's metadata).
        quantity: the gain colouring the links.
        fps: animation frame rate (frames are taken from the log by nearest time).
        vis: a live :class:`meshcat.Visualizer`; default an offline recording.
    """
    task = task_for(log) if task is None else task
    a = log.arrays
    t_log = np.asarray(a["t"], float)
    if t_log.size == 0:
        raise CompliantHandError("the episode log is empty")
    n_frames = int(np.floor((t_log[-1] - t_log[0]) * fps + 1e-9)) + 1
    times = np.arange(n_frames) / fps
    samples = np.clip(np.searchsorted(t_log, t_log[0] + times - 1e-9), 0, len(t_log) - 1)
    data = _set_state(task, log, int(samples[0]))
    viewer = HandViewer.for_task(task, vis=vis, quantity=quantity, data=data, values=a[quantity][samples[0]])
    vis = viewer.vis
    lay = viewer.layout
    anim = ma.Animation(default_framerate=fps)
    ct = np.asarray(a.get("contact_t", np.zeros(0)), float)
    replay = Replay(viewer, anim, times, samples)
    rows_of = [np.flatnonzero(np.abs(ct - t_log[i]) < 1e-9)[:CONTACT_SLOTS] for i in samples]
    slots = max((len(r) for r in rows_of), default=0)  # marker slots this replay ever uses
    for k, i in enumerate(samples):
        data = _set_state(task, log, int(i))
        poses = lay.geom_poses(data)
        colors = lay.link_rgb(a[quantity][i], viewer.scale)
        replay.link_colors.append(colors)
        with anim.at_frame(vis, k) as frame:
            for e, T in zip(lay.entries, poses, strict=True):
                if e.moving:
                    frame[e.path].set_transform(T)
                if e.role == "hand":
                    frame[e.path + "/<object>"].set_property("material.color", "color", list(colors[e.body]))
            rows = rows_of[k]
            for s in range(slots):
                frame[f"{ROOT}/contacts/c{s}"].set_property("visible", "boolean", bool(s < len(rows)))
            for s, r in enumerate(rows):
                pos = a["contact_pos"][r]
                fn = float(a["contact_force"][r])
                f_obj = force_on_object(a, int(r), data)
                base = f"{ROOT}/contacts/c{s}"
                P = np.eye(4)
                P[:3, 3] = pos
                frame[base + "/point"].set_transform(P)
                T_arrow, scale = contact_arrow_pose(pos, f_obj)
                frame[base + "/arrow"].set_transform(T_arrow)
                frame[base + "/arrow"].set_property("scale", "vector3", scale)
                frame[base + "/arrow/<object>"].set_property(
                    "material.color", "color", list(map(float, force_color(fn)))
                )
    return replay


def export_html(
    log: EpisodeLog | str | Path,
    out: str | Path,
    task=None,
    *,
    quantity: str = "stiffness",
    fps: float = DEFAULT_FPS,
    play: bool = True,
) -> Path:
    """Write a self-contained HTML replay of ``log`` (animated hand, objects, gain colours)."""
    log = EpisodeLog.load(log) if isinstance(log, (str, Path)) else log
    replay = build_replay(log, task, quantity=quantity, fps=fps)
    vis = replay.viewer.vis
    vis[f"{ROOT}/legend"].delete()  # the page has an HTML legend instead
    vis.set_animation(replay.animation, play=play, repetitions=1)
    meta = log.meta
    lines = [
        f"{meta.get('task', {}).get('name', '?')} · {meta.get('controller', '?')} · "
        f"seed {meta.get('seed', '?')}",
        "contacts: force on the object, 0–5 N",
    ]
    window = vis.window
    window.html_extra = legend_html(replay.viewer.scale, lines)
    return atomic_write_text(out, window.get_scene())


def play_live(
    log: EpisodeLog | str | Path,
    task=None,
    *,
    quantity: str = "stiffness",
    fps: float = DEFAULT_FPS,
    host: str = LOOPBACK,
) -> Replay:
    """Start a meshcat server (on ``host``, default 127.0.0.1; URL printed) and load the animation.

    ``replay.viewer.vis.window.close()`` stops the server (so does the end of the process);
    if building the animation fails, the server is stopped before the error propagates.
    """
    log = EpisodeLog.load(log) if isinstance(log, (str, Path)) else log
    task = task_for(log) if task is None else task  # an unknown task fails before a server starts
    vis = start_server(host)
    try:
        replay = build_replay(log, task, quantity=quantity, fps=fps, vis=vis)
        vis.set_animation(replay.animation, play=True, repetitions=1)
    except BaseException:
        vis.window.close()
        raise
    return replay
