"""Where position control breaks: contact stiffness × servo bandwidth, position vs adaptive.

The seed's position mode failed in Gazebo/ODE through contact oscillations; under MuJoCo's
default soft contacts (``solref = (0.02, 1)``: a 20 ms time constant) a stiff servo does
not. This campaign makes the contacts stiffer, the way a rigid-contact engine is, and
raises the servo bandwidth, and watches when a controller

* **oscillates**: ``object_contact_chatter`` (finger–object contacts that break and re-form
  within 20 ms: the contact bouncing) above :data:`CHATTER_PER_S` per second of episode;
  ``object_force_hf`` (RMS of the total hand–object force around its 50 ms moving
  average) is reported beside it;
* **loses the object**: the task fails (grasp: not held, or the named fingers off it;
  mouse: fingertips off the surface; cap: not turned);
* **exceeds a force level**: ``object_force_max`` above :data:`FORCE_LIMIT_N`.

Every contact of the scene gets the level's ``solref`` / ``solimp`` through MuJoCo's
override flag (``mjENBL_OVERRIDE``: ``opt.o_solref``, ``opt.o_solimp``, ``o_margin`` 0).
The position servo's bandwidth is its ``bandwidth_hz`` (stability cap 2π·bw·dt ≤ 0.5,
79 Hz at 1 kHz); the adaptive controller's is the bandwidth of its initial weights.

Run: ``python -m compliant_hand.campaigns.contact_sweep --trials 2 --workers 2 --out out/contact_sweep``
(writes ``contact_sweep.json``, ``contact_sweep.md`` and ``contact_sweep.png``).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from compliant_hand.campaigns.grid import cached_task
from compliant_hand.controllers.registry import controller_config, from_config
from compliant_hand.executors import execute
from compliant_hand.io import atomic_write_json, atomic_write_text
from compliant_hand.rollout import run_episode

#: name -> (solref (timeconst [s], dampratio), solimp (dmin, dmax, width [m], mid, power)), softest first.
STIFFNESS: dict[str, tuple[tuple[float, float], tuple[float, float, float, float, float]]] = {
    "default 20 ms": ((0.02, 1.0), (0.9, 0.95, 0.001, 0.5, 2.0)),
    "10 ms": ((0.01, 1.0), (0.95, 0.99, 0.001, 0.5, 2.0)),
    "5 ms": ((0.005, 1.0), (0.99, 0.99, 0.001, 0.5, 2.0)),
    "2 ms (2 dt)": ((0.002, 1.0), (0.99, 0.99, 0.001, 0.5, 2.0)),
}
#: Not in the default grid: an underdamped rigid contact diverges at 1 kHz for every controller
#: (forces of 10^3-10^7 N in a trial run), so it says nothing about the controllers.
UNDERDAMPED = {"2 ms, damping 0.2": ((0.002, 0.2), (0.99, 0.99, 0.001, 0.5, 2.0))}
#: controller -> bandwidths [Hz] swept.
BANDWIDTHS: dict[str, list[float]] = {"position": [10.0, 20.0, 40.0, 75.0], "adaptive": [5.0, 10.0, 20.0]}
TASKS = ("grasp_cube", "turn_cap", "touch_mouse")
CHATTER_PER_S = 5.0  # contact breaks re-formed within 20 ms, per second of episode
FORCE_LIMIT_N = 15.0  # [N] one finger's push on the object above this: too hard


def set_contact_stiffness(model, level: str | None) -> None:
    """Give every contact of ``model`` the stiffness ``level`` (None: the model's own, override off)."""
    import mujoco

    flag = int(mujoco.mjtEnableBit.mjENBL_OVERRIDE)
    if level is None:
        model.opt.enableflags &= ~flag
        return
    solref, solimp = {**STIFFNESS, **UNDERDAMPED}[level]
    model.opt.enableflags |= flag
    model.opt.o_solref[:] = solref
    model.opt.o_solimp[:] = solimp
    model.opt.o_margin = 0.0


def _episode(job: tuple[str, str, float, str, int]) -> tuple[tuple, dict]:
    task_name, controller, bandwidth, level, seed = job
    task = cached_task(task_name)
    config = dict(controller_config(controller))
    config["bandwidth_hz"] = bandwidth
    set_contact_stiffness(task.sim.model, level)
    try:
        log = run_episode(task, from_config(controller, task.hand, config), seed=seed)
    finally:
        set_contact_stiffness(task.sim.model, None)
    m = log.metrics
    keep = (
        "success",
        "object_force_max",
        "object_force_mean",
        "object_force_hf",
        "object_contact_chatter",
        "scenery_force_max",
        "tracking_rms",
    )
    out = {k: float(m[k]) for k in keep if k in m}
    out["duration"] = float(task.spec.duration)
    return job, out


def verdict(cell: Mapping[str, float]) -> list[str]:
    """Which failure modes a cell's mean metrics show: ``oscillates``, ``loses object``, ``too hard``."""
    modes = []
    chatter_rate = cell["object_contact_chatter"] / max(cell["duration"], 1e-9)
    if chatter_rate > CHATTER_PER_S:
        modes.append("oscillates")
    if cell["success"] < 1.0:
        modes.append("loses object")
    if cell["object_force_max"] > FORCE_LIMIT_N:
        modes.append("too hard")
    return modes


def contact_sweep(
    out: str | Path,
    *,
    tasks: Sequence[str] = TASKS,
    trials: int = 2,
    levels: Sequence[str] = tuple(STIFFNESS),
    bandwidths: Mapping[str, Sequence[float]] = BANDWIDTHS,
    workers: int | None = None,
    progress: bool = True,
    figure: bool = True,
    executor: str | None = None,
) -> dict:
    """Run the sweep; write ``contact_sweep.{json,md,png}`` under ``out``; return the JSON content.

    ``executor`` is any of :data:`compliant_hand.executors.EXECUTORS` (default: the process pool).
    """
    jobs = [
        (t, c, bw, lv, s)
        for c, values in bandwidths.items()
        for bw in values
        for lv in levels
        for t in tasks
        for s in range(trials)
    ]
    rows = execute(
        _episode, jobs, workers=workers, progress=progress, what="contact-sweep episodes", executor=executor
    )
    cells: dict[str, dict] = {}
    for (t, c, bw, lv, _s), m in rows:
        key = f"{t}|{c}|{bw:g}|{lv}"
        cells.setdefault(key, {"task": t, "controller": c, "bandwidth_hz": bw, "level": lv, "_m": []})
        cells[key]["_m"].append(m)
    for cell in cells.values():
        ms = cell.pop("_m")
        for k in ms[0]:
            cell[k] = float(np.mean([m[k] for m in ms]))
        cell["trials"] = len(ms)
    known = {**STIFFNESS, **UNDERDAMPED}
    result = {
        "tasks": list(tasks),
        "trials": trials,
        "levels": {lv: {"solref": known[lv][0], "solimp": known[lv][1]} for lv in levels},
        "bandwidths": {c: list(v) for c, v in bandwidths.items()},
        "cells": sorted(cells.values(), key=lambda c: (c["task"], c["controller"], c["bandwidth_hz"])),
    }
    return write_report(result, out, figure=figure)


def write_report(
    result: dict, out: str | Path, *, figure: bool = True, levels: Sequence[str] | None = None
) -> dict:
    """(Re)judge the cells with the current thresholds and write ``contact_sweep.{json,md,png}``.

    ``levels`` keeps only those stiffness levels (e.g. to redraw a stored sweep without one).
    """
    if levels is not None:
        result = dict(result)
        result["levels"] = {lv: result["levels"][lv] for lv in levels}
        result["cells"] = [c for c in result["cells"] if c["level"] in levels]
    for cell in result["cells"]:
        cell["modes"] = verdict(cell)
    result["thresholds"] = {"chatter_per_s": CHATTER_PER_S, "force_limit_N": FORCE_LIMIT_N}
    out = Path(out)
    atomic_write_json(out / "contact_sweep.json", result)
    atomic_write_text(out / "contact_sweep.md", markdown(result))
    if figure:
        draw(result, out / "contact_sweep.png")
    return result


def markdown(result: Mapping) -> str:
    """One table per task: rows = controller and bandwidth, columns = stiffness level."""
    levels = list(result["levels"])
    lines = []
    for task in result["tasks"]:
        lines += [
            f"### {task}",
            "",
            "cell: success / max object force [N] / force oscillation RMS [N] / chatter [1/s]; failure modes",
            "",
            "| controller | bandwidth [Hz] | " + " | ".join(levels) + " |",
            "|---|---|" + "---|" * len(levels),
        ]
        by = {
            (c["controller"], c["bandwidth_hz"], c["level"]): c for c in result["cells"] if c["task"] == task
        }
        for controller, values in result["bandwidths"].items():
            for bw in values:
                cells = []
                for lv in levels:
                    c = by.get((controller, bw, lv))
                    if c is None:
                        cells.append("-")
                        continue
                    rate = c["object_contact_chatter"] / c["duration"]
                    flags = ", ".join(c["modes"]) or "ok"
                    cells.append(
                        f"{c['success']:.0%} / {c['object_force_max']:.1f} / {c['object_force_hf']:.2f} / "
                        f"{rate:.1f}; {flags}"
                    )
                lines.append(f"| {controller} | {bw:g} | " + " | ".join(cells) + " |")
        lines.append("")
    th = result["thresholds"]
    lines.append(
        f"Modes: oscillates = chatter (finger contacts breaking and re-forming within 20 ms) > "
        f"{th['chatter_per_s']:g}/s; loses object = task failed; too hard = max object force > "
        f"{th['force_limit_N']:g} N. Mean over {result['trials']} seeds."
    )
    return "\n".join(lines) + "\n"


def draw(result: Mapping, path: Path) -> Path:
    """Heat maps (task × controller) of the contact chatter rate, with the max force and failures."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    levels = list(result["levels"])
    controllers = list(result["bandwidths"])
    tasks = list(result["tasks"])
    th = result["thresholds"]
    fig, axes = plt.subplots(
        len(tasks),
        len(controllers),
        figsize=(3.9 * len(controllers) + 1.2, 2.5 * len(tasks) + 0.6),
        squeeze=False,
        constrained_layout=True,
    )
    im = None
    for i, task in enumerate(tasks):
        for j, controller in enumerate(controllers):
            ax = axes[i][j]
            bws = result["bandwidths"][controller]
            grid = np.full((len(bws), len(levels)), np.nan)
            marks = {}
            for c in result["cells"]:
                if c["task"] == task and c["controller"] == controller and c["level"] in levels:
                    r, k = bws.index(c["bandwidth_hz"]), levels.index(c["level"])
                    grid[r, k] = c["object_contact_chatter"] / c["duration"]
                    marks[r, k] = c
            im = ax.imshow(grid, cmap="magma_r", vmin=0.0, vmax=50.0, aspect="auto", origin="lower")
            for (r, k), c in marks.items():
                text = f"{c['object_force_max']:.0f} N"
                if "loses object" in c["modes"]:
                    text += " ✗"
                elif "too hard" in c["modes"]:
                    text += " !"
                colour = "white" if grid[r, k] > 30 else "black"
                ax.text(k, r, text, ha="center", va="center", fontsize=6.5, color=colour)
            ax.set_xticks(range(len(levels)), [lv.replace(" (", "\n(") for lv in levels], fontsize=6)
            ax.set_yticks(range(len(bws)), [f"{b:g}" for b in bws], fontsize=7)
            ax.set_title(f"{task}: {controller}", fontsize=8)
            if j == 0:
                ax.set_ylabel("bandwidth [Hz]", fontsize=7)
            if i == len(tasks) - 1:
                ax.set_xlabel("contact time constant (solref)", fontsize=7)
    if im is not None:
        fig.colorbar(im, ax=axes, shrink=0.6, label="contact chatter [breaks re-formed < 20 ms per s]")
    fig.suptitle(
        "Contact stiffness x servo bandwidth (mean of the trials).\nText: max force of one finger on "
        f"the object; ! above {th['force_limit_N']:g} N, ✗ task failed. "
        f"Oscillating: chatter > {th['chatter_per_s']:g}/s.",
        fontsize=8,
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m compliant_hand.campaigns.contact_sweep``: run the sweep, print the tables."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/contact_sweep")
    p.add_argument("--trials", type=int, default=2)
    p.add_argument("--tasks", default=",".join(TASKS))
    p.add_argument("--workers", type=int, default=None)
    args = p.parse_args(argv)
    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    result = contact_sweep(args.out, tasks=tasks, trials=args.trials, workers=args.workers)
    print(markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
