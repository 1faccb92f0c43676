"""Small gain sweep that sets each controller's task config, the same way for all three.

For every controller one gain knob is swept over the same tasks and seeds:

* fixed: the impedance bandwidth ``bandwidth_hz`` (K = m ω², D = 2 ω m per joint);
* adaptive: the bandwidth of its *initial* weights (same formula), adaptation as shipped;
* position: the servo bandwidth ``bandwidth_hz`` (its stability check caps ω·dt ≤ 0.5).

Selection rule (identical for every controller): the highest mean success rate over all
tasks and seeds; ties go to the lower mean of the per-episode max contact force. The
winner is what ``tasks/controllers/NAME.yaml`` should hold; the table is written to
``out/sweep/sweep.md`` and ``sweep.json``.

Usage: ``python benchmarks/sweep_gains.py [--trials 1] [--workers 2] [--tasks all]``
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

GRID = {
    "fixed": [5.0, 10.0, 15.0, 20.0, 30.0],
    "adaptive": [5.0, 10.0, 15.0, 20.0],
    "position": [10.0, 20.0, 30.0, 50.0],
}
_CACHE: dict = {}


def _episode(job):
    task_name, controller, bandwidth, seed = job
    from compliant_hand.controllers.registry import from_config
    from compliant_hand.experiment import controller_config
    from compliant_hand.rollout import run_episode
    from compliant_hand.scenarios import make_task

    if task_name not in _CACHE:
        _CACHE[task_name] = make_task(task_name)
    task = _CACHE[task_name]
    config = dict(controller_config(controller))
    config["bandwidth_hz"] = bandwidth
    log = run_episode(task, from_config(controller, task.hand, config), seed)
    return task_name, controller, bandwidth, seed, log.metrics


def main(argv=None) -> int:
    from tqdm import tqdm

    from compliant_hand.io import atomic_write_json, atomic_write_text
    from compliant_hand.scenarios import ALL_TASKS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=1)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--tasks", default="all")
    parser.add_argument("--out", default="out/sweep")
    args = parser.parse_args(argv)
    tasks = list(ALL_TASKS) if args.tasks == "all" else args.tasks.split(",")
    jobs = [
        (t, c, bw, s) for c, grid in GRID.items() for bw in grid for t in tasks for s in range(args.trials)
    ]
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        for row in tqdm(pool.map(_episode, jobs), total=len(jobs), unit="episode"):
            rows.append(row)
    table = {}
    for t, c, bw, _seed, m in rows:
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
    out = Path(args.out)
    atomic_write_text(out / "sweep.md", "\n".join(lines) + "\n")
    atomic_write_json(
        out / "sweep.json",
        {
            "grid": GRID,
            "trials": args.trials,
            "tasks": tasks,
            "best": best,
            "rows": [list(r[:4]) + [r[4]] for r in rows],
        },
    )
    print("\n".join(lines))
    print(json.dumps({"best": best}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
