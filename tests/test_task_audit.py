"""Scene audit: every task does what its description says (one episode per task and controller, seed 7).

The scene is audited with the fixed-gain baseline, a controller that follows the
demonstrator with constant gains, and again with the adaptive controller. The adaptive
episode must meet every criterion but the penetration: its stiffness winds up while a
biased target lies inside the object (the law integrates e²), to 15-23 N per finger, which
MuJoCo's soft contacts (solref 20 ms) meet with 4-6 mm; that is the controller's doing, not
the scene's, so it is only held to :data:`MAX_ADAPTIVE_PENETRATION` and reported.

Per task, from MuJoCo's contacts at every 1 ms step:

* hand–object penetration <= 3 mm, hand–scenery penetration <= 1 mm;
* hand–scenery force <= 5 N before the release (the whole episode without one);
* the named fingers on the object before the release (grasps: TH, FF and LF, the thumb
  opposing FF / LF), on the handle while pulling (door: >= 3 fingers), on the cap while
  turning, on the mouse after settling;
* no task progress before the phase that should produce it (the object does not slide on
  its support before release, door and cap do not move before their phase).

Run as a script (``python tests/test_task_audit.py [TASK ...]``) it prints the table the
README quotes.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np
import pytest

from compliant_hand.controllers.registry import controller_config, from_config
from compliant_hand.rollout import run_episode
from compliant_hand.scenarios import ALL_TASKS
from compliant_hand.scenarios.task import PATH_MARGIN, REGIONS, Task

SEED = 7  # not one of the seeds the tasks were designed with (0..2)
MAX_OBJECT_PENETRATION = 0.003  # [m]
MAX_ADAPTIVE_PENETRATION = 0.008  # [m] a guard only (see the module docstring)
AUDIT_CONTROLLERS = ("fixed", "adaptive")
MAX_SCENERY_PENETRATION = 0.001  # [m]
MAX_SCENERY_FORCE = 5.0  # [N] before release
MAX_SHIFT_BEFORE_RELEASE = 0.005  # [m] the object on its support while the hand closes
MAX_ANGLE_BEFORE_PHASE = 0.05  # [rad]
WINDOW = 0.5  # [s] before the release: the grasp must be closed by then
MIN_FRACTION = 0.8


@dataclass
class Audit:
    """What one episode did, in the audit's terms."""

    task: str
    controller: str
    seed: int
    metrics: dict
    object_penetration: float = 0.0  # [m] deepest hand–object overlap over all steps
    scenery_penetration: float = 0.0  # [m] deepest hand–scenery overlap
    window: tuple[float, float] = (0.0, 0.0)  # [s] where the named fingers are checked
    fractions: dict[str, float] = field(default_factory=dict)  # finger -> fraction of samples on the object
    required: tuple[str, ...] = ()
    min_required: int = 0  # how many of ``required`` must reach MIN_FRACTION
    opposition: float = float("nan")  # cos(angle) between the thumb's and FF/LF's mean normals


def _window(task: Task) -> tuple[tuple[float, float], tuple[str, ...], int, str | None]:
    """Where the named fingers are checked: (window [s], fingers, how many must be on, body)."""
    spec, success = task.spec, task.spec.success
    kind = success["kind"]
    if kind == "hold":
        release = spec.release_time
        return (release - WINDOW, release), tuple(success["fingers"]), len(success["fingers"]), None
    if kind == "door":  # hooked on the handle bar (not the leaf) while pulling
        return (success["phase_start"] + 0.6, spec.duration), ("FF", "MF", "RF", "LF"), 3, "handle"
    if kind == "cap":
        end = max(k.t for k in spec.keyframes if k.tips)
        return (success["phase_start"], end), tuple(spec.fingers), 3, None
    fingers = tuple(success["fingers"])
    return (success["settle_time"], spec.duration), fingers, len(fingers), None


def audit_episode(task: Task, controller: str = "adaptive", seed: int = SEED) -> Audit:
    """Run one episode of ``task`` and measure it (penetrations at every step, contacts per finger)."""
    model, data = task.sim.model, task.sim.data
    hand = np.zeros(model.nbody, dtype=bool)
    hand[task.hand_body_ids] = True
    deepest = {"object": 0.0, "scenery": 0.0}

    def on_step(k: int, t: float) -> None:
        n = data.ncon
        if n == 0:
            return
        con = data.contact
        dist = con.dist[:n]
        if dist.min() >= 0.0:
            return
        bodies = model.geom_bodyid[con.geom[:n]]
        for i in np.flatnonzero(dist < 0.0):
            b1, b2 = bodies[i]
            if hand[b1] == hand[b2]:
                continue
            other = b2 if hand[b1] else b1
            key = "object" if task.is_object[other] else "scenery"
            deepest[key] = max(deepest[key], float(-dist[i]))

    ctrl = from_config(controller, task.hand, controller_config(controller))
    log = run_episode(task, ctrl, seed=seed, on_step=on_step)
    window, required, min_required, body = _window(task)
    a = log.arrays
    audit = Audit(task.spec.name, controller, seed, log.metrics, deepest["object"], deepest["scenery"])
    audit.window, audit.required, audit.min_required = window, required, min_required
    t, ct = a["t"], a["contact_t"]
    in_window = (t >= window[0] - 1e-9) & (t < window[1] - 1e-9)
    rows = (a["contact_on_object"] == 1) & (ct >= window[0] - 1e-9) & (ct < window[1] - 1e-9)
    if body is not None:
        rows &= a["contact_other"] == log.meta["body_names"].index(body)
    n = max(1, int(in_window.sum()))
    normals = {}
    for finger in REGIONS[:5]:
        sel = rows & (a["contact_region"] == REGIONS.index(finger))
        audit.fractions[finger] = np.unique(a["contact_t"][sel]).size / n
        if sel.any():  # the force on the object from this finger, summed: its pressing direction
            f = -a["contact_fvec"][sel].sum(axis=0)
            normals[finger] = f / max(np.linalg.norm(f), 1e-12)
    if "TH" in normals and ("FF" in normals or "LF" in normals):
        others = [normals[f] for f in ("FF", "LF") if f in normals]
        audit.opposition = float(np.mean([normals["TH"] @ o for o in others]))
    return audit


def progress_before_phase(audit: Audit) -> tuple[str, float, float]:
    """(metric, value, limit) of the task progress that must not happen before its phase."""
    m = audit.metrics
    if "object_shift_before_release" in m:
        return "object_shift_before_release", m["object_shift_before_release"], MAX_SHIFT_BEFORE_RELEASE
    for name in ("door_angle_before_phase", "cap_angle_before_phase"):
        if name in m:
            return name, m[name], MAX_ANGLE_BEFORE_PHASE
    return "none", 0.0, 1.0


def format_audit(a: Audit) -> str:
    """One line per episode: fingers on the object, penetrations, forces, progress before the phase."""
    on = " ".join(f"{f} {a.fractions.get(f, 0.0):.0%}" for f in REGIONS[:5])
    name, value, _ = progress_before_phase(a)
    m = a.metrics
    return (
        f"{a.task:<15} {a.controller:<8} seed {a.seed}: success {m.get('success', 0):.0f}; on object "
        f"[{a.window[0]:.2f}, {a.window[1]:.2f}) s: {on}; opposition {a.opposition:+.2f}; "
        f"penetration obj {a.object_penetration * 1000:.1f} mm, "
        f"scenery {a.scenery_penetration * 1000:.1f} mm; "
        f"scenery F before release {m['scenery_force_max_before_release']:.2f} N "
        f"(max {m['scenery_force_max']:.2f}); "
        f"object F max {m['object_force_max']:.2f} mean {m['object_force_mean']:.2f} N; {name} {value:.4f}"
    )


@pytest.mark.parametrize("name", ALL_TASKS)
def test_reference_keeps_clear_of_the_scenery(name):
    """Every 10 ms of the clean reference, the hand placed at q_ref stays >= 1 mm from the scenery.

    Independent of the task's own check (``mj_geomDistance``): MuJoCo's collision detection
    on a copy of the task model whose scenery geoms carry a 1 mm margin, so any hand–scenery
    pair closer than that shows up in ``data.contact`` (with its distance ``dist``).
    """
    import copy

    import mujoco

    from compliant_hand.campaigns.grid import cached_task

    task = cached_task(name)
    model = copy.copy(task.sim.model)
    scenery = np.isin(model.geom_bodyid, task.scenery_ids)
    model.geom_margin[scenery] = PATH_MARGIN
    data = mujoco.MjData(model)
    hand = np.zeros(model.nbody, dtype=bool)
    hand[task.hand_body_ids] = True
    is_scenery = np.zeros(model.nbody, dtype=bool)
    is_scenery[task.scenery_ids] = True
    qpos0 = task.clearance.qpos0
    worst = (np.inf, 0.0, "")
    for t in np.arange(0.0, task.spec.duration + 1e-9, 0.01):
        data.qpos[:] = qpos0
        data.qpos[task.sim.joint_map.qpos_index] = task.reference(float(t))
        mujoco.mj_forward(model, data)
        for i in range(data.ncon):
            c = data.contact[i]
            b1, b2 = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
            if (hand[b1] and is_scenery[b2]) or (hand[b2] and is_scenery[b1]):
                if c.dist < worst[0]:
                    worst = (
                        float(c.dist),
                        float(t),
                        f"{model.geom(c.geom1).name} - {model.geom(c.geom2).name}",
                    )
    assert worst[0] >= PATH_MARGIN - 1e-9, (
        f"{name}: {worst[2]} at {worst[0] * 1000:.2f} mm, t = {worst[1]:.2f} s"
    )


@pytest.mark.parametrize("controller", AUDIT_CONTROLLERS)
@pytest.mark.parametrize("name", ALL_TASKS)
def test_task_audit(name, controller):
    from compliant_hand.campaigns.grid import cached_task

    a = audit_episode(cached_task(name), controller)
    report = format_audit(a)
    limit = MAX_ADAPTIVE_PENETRATION if controller == "adaptive" else MAX_OBJECT_PENETRATION
    assert a.object_penetration <= limit, report
    assert a.scenery_penetration <= MAX_SCENERY_PENETRATION, report
    assert a.metrics["scenery_force_max_before_release"] <= MAX_SCENERY_FORCE, report
    on = [f for f in a.required if a.fractions.get(f, 0.0) >= MIN_FRACTION]
    assert len(on) >= a.min_required, f"fingers on the object: {on} of {a.required}; {report}"
    if a.task.startswith("grasp"):
        assert a.opposition < -0.5, f"the thumb does not oppose FF/LF: {report}"
    metric, value, limit = progress_before_phase(a)
    assert value < limit, f"{metric} = {value:.4f} >= {limit}: {report}"
    assert a.metrics["success"] == 1.0, report


if __name__ == "__main__":
    from compliant_hand.campaigns.grid import cached_task

    for name in sys.argv[1:] or ALL_TASKS:
        for controller in ("fixed", "adaptive", "position"):
            print(format_audit(audit_episode(cached_task(name), controller)))


def test_contact_sheet_renders_views_and_instants(tmp_path):
    """A small sheet: 3 views × the given instants, written as a PNG (skipped without offscreen GL).

    MuJoCo picks its GL backend when it is first imported, so the sheet is drawn in a fresh
    interpreter with ``MUJOCO_GL=egl``, as ``compliant-hand render`` would be run.
    """
    import os
    import subprocess

    from PIL import Image

    from compliant_hand.scenarios import load_scenario
    from compliant_hand.viz.contact_sheet import VIEWS, key_instants

    spec = load_scenario("grasp_cube")
    instants = key_instants(spec)
    assert len(instants) == 4 and instants == sorted(instants)
    assert instants[1] < spec.release_time < instants[2]  # one before the release, one after
    path = tmp_path / "sheet.png"
    code = (
        "from compliant_hand.viz.contact_sheet import render_sheet; "
        f"render_sheet('grasp_cube', {str(path)!r}, controller='fixed', instants=[3.0, 5.0], size=(64, 48))"
    )
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    if run.returncode != 0 and ("OpenGL" in run.stderr or "EGL" in run.stderr or "GL" in run.stderr):
        pytest.skip(f"no offscreen rendering here: {run.stderr.strip().splitlines()[-1]}")
    assert run.returncode == 0, run.stderr
    image = Image.open(path)
    assert image.width >= 2 * 64 and image.height >= len(VIEWS) * 48
