"""The gain sweep that sets each controller's task config, the same way for all three.

For every controller one gain knob is swept over the same tasks and seeds:

* fixed: the impedance bandwidth ``bandwidth_hz`` (K = m ω², D = 2 ω m per joint);
* adaptive: the bandwidth of its *initial* weights (same formula), adaptation as shipped;
* position: the servo bandwidth ``bandwidth_hz`` (its stability check caps ω·dt ≤ 0.5).

Selection rule (identical for every controller): the highest mean success rate over all
tasks and seeds; ties go to the lower mean of the per-episode max contact force. The
winner is what ``tasks/controllers/NAME.yaml`` should hold; the table is written to
``OUT/sweep.md`` and ``OUT/sweep.json``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from compliant_hand.campaigns.grid import (
    cached_task,
    load_controller_config,
    ship_controller_config,
    ship_scenario,
)
from compliant_hand.controllers.registry import from_config
from compliant_hand.executors import Executor, execute
from compliant_hand.io import atomic_write_json, atomic_write_text
from compliant_hand.rollout import run_episode

#: controller -> the bandwidths [Hz] tried.
GRID: dict[str, list[float]] = {
    "fixed": [5.0, 10.0, 15.0, 20.0, 30.0],
    "adaptive": [5.0, 10.0, 15.0, 20.0],
    "position": [10.0, 20.0, 30.0, 50.0],
}


def _episode(job: tuple) -> tuple[str, str, float, int, dict]:
    task_name, controller, bandwidth, seed, scenario, base = job
    task = cached_task(scenario)
    config = dict(load_controller_config(base))
    config["bandwidth_hz"] = bandwidth
    log = run_episode(task, from_config(controller, task.hand, config), seed=seed)
    return task_name, controller, bandwidth, seed, log.metrics


def sweep(
    tasks: Sequence[str],
    trials: int,
    out: str | Path,
    *,
    grid: Mapping[str, Sequence[float]] = GRID,
    workers: int | None = None,
    progress: bool = True,
    executor: str | Executor | None = None,
    ray_address: str | None = None,
) -> dict:
    """Run the sweep, write ``sweep.md`` and ``sweep.json`` under ``out``; return the JSON content.

    ``executor`` / ``ray_address``: where the episodes run (``serial``, ``process`` (default)
    or ``ray``; see :func:`~compliant_hand.executors.make_executor`).
    """
    scenarios = {t: ship_scenario(t) for t in tasks}
    configs = {c: ship_controller_config(c) for c in grid}
    jobs = [
        (t, c, bw, s, scenarios[t], configs[c])
        for c, values in grid.items()
        for bw in values
        for t in tasks
        for s in range(trials)
    ]
    rows = execute(
        _episode,
        jobs,
        workers=workers,
        progress=progress,
        what="sweep episodes",
        executor=executor,
        ray_address=ray_address,
    )
    table: dict[str, dict] = {}
    for t, c, bw, _seed, m in sorted(rows, key=lambda r: r[:4]):
        entry = table.setdefault(c, {}).setdefault(bw, {"success": [], "max_force": [], "per_task": {}})
        entry["success"].append(m["success"])
        entry["max_force"].append(m["max_contact_force"])
        entry["per_task"].setdefault(t, []).append(m["success"])
    lines = [
        "| controller | bandwidth [Hz] | mean success | mean max force [N] | tasks succeeded |",
        "|---|---|---|---|---|",
    ]
    best = {}
    for c, per in table.items():
        scored = []
        for bw, e in sorted(per.items()):
            ok = [t for t, v in e["per_task"].items() if np.mean(v) > 0]
            lines.append(
                f"| {c} | {bw:g} | {np.mean(e['success']):.2f} | {np.mean(e['max_force']):.2f} | "
                f"{', '.join(ok) or '-'} |"
            )
            scored.append((-np.mean(e["success"]), np.mean(e["max_force"]), bw))
        best[c] = min(scored)[2]
    lines.append("")
    lines += [f"selected {c}: bandwidth_hz = {bw:g}" for c, bw in best.items()]
    out = Path(out)
    atomic_write_text(out / "sweep.md", "\n".join(lines) + "\n")
    result = {
        "grid": {c: list(v) for c, v in grid.items()},
        "trials": trials,
        "tasks": list(tasks),
        "best": best,
        "rows": [list(r[:4]) + [r[4]] for r in sorted(rows, key=lambda r: r[:4])],
        "table": "\n".join(lines),
    }
    atomic_write_json(out / "sweep.json", result)
    return result
