"""The fault-injection campaign (fault × controller × task × trials), ``compliant-hand faults``.

Every run is written atomically to ``DIR/runs/FAULT/TASK/CONTROLLER/seed_S.json`` (its
metrics, the fault's parameters, the controller's parameters summary and the gain check);
a rerun skips runs whose file exists, so a killed campaign resumes without redoing work.
``DIR/faults.json`` and ``DIR/faults.md`` are rebuilt from the run files at the end.

Example::

    compliant-hand faults --tasks all --controllers adaptive,fixed,position --trials 2 --out out/faults
"""

from __future__ import annotations

import contextlib
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from compliant_hand.campaigns.grid import (
    cached_task,
    load_controller_config,
    ship_controller_config,
    ship_scenario,
    split_done,
)
from compliant_hand.controllers.registry import controller_config, from_config
from compliant_hand.exceptions import CompliantHandError, InvalidParameterError
from compliant_hand.executors import Executor, execute
from compliant_hand.io import atomic_write_json, atomic_write_text
from compliant_hand.results import run_key
from compliant_hand.rollout import run_episode
from compliant_hand.scenarios import load_scenario
from compliant_hand.scenarios.success import SUCCESS_KINDS

GAIN_TOLERANCE = 1e-9  # relative slack on the stiffness bound (rounding in θᵀg)


def run_path(out: Path, fault: str, task: str, controller: str, seed: int) -> Path:
    """Where one run's result lives."""
    return Path(out) / "runs" / fault / task / controller / f"seed_{seed}.json"


def _gain_check(ctrl, log) -> dict[str, Any]:
    """Max K_s over the episode against the controller's bound (adaptive controllers only)."""
    k_max = getattr(ctrl, "k_max", None)
    if k_max is None or not hasattr(ctrl, "theta"):
        return {"gains_bounded": None, "max_stiffness": float(np.max(log.arrays["stiffness"], initial=0.0))}
    stiff = np.asarray(log.arrays["stiffness"], dtype=float)
    theta = ctrl.theta
    per_joint = np.max(stiff, axis=0) if stiff.size else np.zeros(ctrl.nv)
    finite = bool(np.isfinite(stiff).all() and np.isfinite(theta).all())
    within = bool((per_joint <= k_max * (1 + GAIN_TOLERANCE) + 1e-12).all())
    worst = int(np.argmax(per_joint / np.where(k_max > 0, k_max, np.inf)))
    return {
        "gains_bounded": finite and within,
        "gains_finite": finite,
        "max_stiffness": float(np.max(per_joint)),
        "max_stiffness_over_bound": float(per_joint[worst] / k_max[worst]) if k_max[worst] > 0 else None,
        "max_abs_theta": float(np.max(np.abs(theta))),
        "bounds_enforced": bool(getattr(ctrl, "bounds", False)),
    }


def fault_run_key(fault_name: str, task_name: str, controller: str) -> str:
    """What a run file must have been made with to be reused on resume (see results.run_key)."""
    return f"{fault_name}|{run_key(task_name, controller, 'none', 'scripted')}"


def run_one(
    fault_name: str,
    task_name: str,
    controller: str,
    seed: int,
    task=None,
    *,
    config: dict | None = None,
    key: str | None = None,
) -> dict[str, Any]:
    """Run one episode of ``task_name`` with ``controller`` under fault ``fault_name``; return its record.

    ``task``, ``config`` (the controller's parameters) and ``key`` (the run key) default to
    what this machine's files say; a campaign passes the driver's (shipped) ones.
    """
    from compliant_hand.faults import get_fault, unmodelled_friction

    fault = get_fault(fault_name)
    if task is None:
        task = cached_task(task_name)
    hooks = fault.hooks(task)
    hand = task.hand if fault.controller_hand is None else fault.controller_hand(task, seed)
    ctrl = from_config(controller, hand, controller_config(controller) if config is None else config)
    friction = fault.plant_friction(task) if fault.plant_friction is not None else None
    record: dict[str, Any] = {
        "run_key": fault_run_key(fault_name, task_name, controller) if key is None else key,
        "fault": fault_name,
        "fault_kind": fault.kind,
        "fault_params": fault.params,
        "task": task_name,
        "controller": controller,
        "seed": int(seed),
        "hooks": [h.params() for h in hooks],
        "controller_model": hand.name,
        "plant_frictionloss": None if friction is None else [float(x) for x in friction],
        "task_kind": task.spec.success["kind"],
        "task_metric": SUCCESS_KINDS[task.spec.success["kind"]].headline,
    }
    ctx = unmodelled_friction(task.sim, friction) if friction is not None else contextlib.nullcontext()
    try:
        with ctx:
            log = run_episode(task, ctrl, seed=seed, hooks=hooks)
    except CompliantHandError as exc:  # a clear refusal (e.g. diverged plant): recorded, counted
        record.update(error=f"{type(exc).__name__}: {exc}", metrics={"success": 0.0})
        return record
    record["metrics"] = {k: float(v) for k, v in log.metrics.items()}
    record["counters"] = log.meta["counters"]
    record.update(_gain_check(ctrl, log))
    return record


def _job(args: tuple) -> dict[str, Any]:
    """One fault run on any executor (files shipped, run key from the driver); the driver saves it."""
    fault, task_name, controller, seed, key, scenario, config = args
    task = cached_task(scenario)
    return run_one(fault, task_name, controller, seed, task, config=load_controller_config(config), key=key)


def _load(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def sweep_partial(out: Path) -> int:
    """Delete the temp files a killed writer left under ``out/runs``; return how many.

    Atomic writes never leave a partial result file, only these hidden ``.*.tmp`` files.
    """
    n = 0
    runs = Path(out) / "runs"
    if runs.is_dir():
        for tmp in runs.rglob(".*.tmp"):
            with contextlib.suppress(OSError):
                tmp.unlink()
                n += 1
    return n


def run_campaign(
    tasks: Sequence[str],
    controllers: Sequence[str],
    faults: Sequence[str],
    trials: int,
    out: str | Path,
    *,
    seed: int = 0,
    workers: int | None = None,
    progress: bool = True,
    executor: str | Executor | None = None,
    ray_address: str | None = None,
) -> dict:
    """Run (or resume) the campaign and write ``faults.json`` and ``faults.md``; return the summary.

    ``executor`` / ``ray_address``: where the runs execute (``serial``, ``process`` (default)
    or ``ray``; see :func:`~compliant_hand.executors.make_executor`); every run file is
    written here, by the driver, as its record arrives.
    """
    from compliant_hand.faults import get_fault

    out = Path(out)
    if not (tasks and controllers and faults):
        raise InvalidParameterError("the campaign needs at least one task, one controller and one fault")
    for t in tasks:
        load_scenario(t)  # UnknownNameError / ScenarioError naming the task
    for c in controllers:
        controller_config(c)
    for f in faults:
        get_fault(f)
    if trials < 1:
        raise InvalidParameterError(f"trials must be >= 1, got {trials}")
    sweep_partial(out)
    all_runs = [
        (f, t, c, s) for f in faults for t in tasks for c in controllers for s in range(seed, seed + trials)
    ]
    keys = {(f, t, c): fault_run_key(f, t, c) for f in faults for t in tasks for c in controllers}
    jobs, done = split_done(all_runs, lambda r: run_path(out, *r), lambda r: keys[r[:3]])
    scenarios = {t: ship_scenario(t) for t in {r[1] for r in jobs}}
    configs = {c: ship_controller_config(c) for c in {r[2] for r in jobs}}
    payload = [(f, t, c, s, keys[f, t, c], scenarios[t], configs[c]) for f, t, c, s in jobs]

    def save(job: tuple, record: dict[str, Any]) -> None:
        atomic_write_json(run_path(out, *job[:4]), record)

    execute(
        _job,
        payload,
        workers=workers,
        progress=progress,
        what="fault runs",
        done=len(done),
        executor=executor,
        ray_address=ray_address,
        on_result=save,
    )
    config = {
        "tasks": list(tasks),
        "controllers": list(controllers),
        "faults": list(faults),
        "trials": trials,
        "seed": seed,
    }
    return summarise(out, all_runs, config)


def summarise(out: Path, runs: Sequence[tuple[str, str, str, int]], config: dict) -> dict:
    """Aggregate the run files into ``faults.json`` / ``faults.md``."""
    from compliant_hand import __version__
    from compliant_hand.faults import FAULTS

    results: dict[str, dict] = {}
    for f, t, c, s in runs:
        rec = _load(run_path(out, f, t, c, s))
        if rec is None:
            raise CompliantHandError(f"run file missing after the campaign: {run_path(out, f, t, c, s)}")
        e = results.setdefault(f, {}).setdefault(c, {}).setdefault(t, {"_r": []})
        e["_r"].append(rec)
    total_bad = 0
    for per_c in results.values():
        for per_t in per_c.values():
            for e in per_t.values():
                recs = e.pop("_r")
                ok = [r for r in recs if "error" not in r]
                name = recs[0]["task_metric"]
                kind = recs[0].get("task_kind")
                metric = [r["metrics"].get(name, math.nan) for r in ok]
                bounded = [r.get("gains_bounded") for r in ok]
                e.update(
                    trials=len(recs),
                    errors=len(recs) - len(ok),
                    error_messages=sorted({r["error"] for r in recs if "error" in r}),
                    success_rate=float(np.mean([r["metrics"].get("success", 0.0) for r in recs])),
                    task_metric=name,
                    task_kind=kind,
                    task_metric_mean=float(np.mean(metric)) if metric else None,
                    tracking_rms=float(np.mean([r["metrics"]["tracking_rms"] for r in ok])) if ok else None,
                    peak_tau=float(max((r["metrics"]["peak_tau"] for r in ok), default=0.0)),
                    nonfinite_torques=int(sum(r["metrics"]["nonfinite_torques"] for r in ok)),
                    out_of_limit_torques=int(sum(r["metrics"]["out_of_limit_torques"] for r in ok)),
                    gains_bounded=None if all(b is None for b in bounded) else bool(all(bounded)),
                    max_stiffness=float(max((r.get("max_stiffness", 0.0) for r in ok), default=0.0)),
                    max_stiffness_over_bound=max(
                        (
                            r["max_stiffness_over_bound"]
                            for r in ok
                            if r.get("max_stiffness_over_bound") is not None
                        ),
                        default=None,
                    ),
                )
                total_bad += e["nonfinite_torques"] + e["out_of_limit_torques"]
    summary = {
        "version": __version__,
        "config": config,
        "faults": {
            n: {"kind": FAULTS[n].kind, "description": FAULTS[n].description, "params": FAULTS[n].params}
            for n in config["faults"]
        },
        "results": results,
        "nonfinite_or_out_of_limit_total": int(total_bad),
        "all_gains_bounded": all(
            e["gains_bounded"] is not False
            for pc in results.values()
            for pt in pc.values()
            for e in pt.values()
        ),
        "errors_total": int(
            sum(e["errors"] for pc in results.values() for pt in pc.values() for e in pt.values())
        ),
    }
    atomic_write_json(out / "faults.json", summary)
    atomic_write_text(out / "faults.md", markdown(summary))
    return summary


def _fmt_metric(kind: str | None, value: float | None) -> str:
    if value is None or not math.isfinite(value) or kind not in SUCCESS_KINDS:
        return "-"
    return SUCCESS_KINDS[kind].format(value, ".3g")


def markdown(summary: dict) -> str:
    """The campaign as Markdown: a condensed fault × controller table, then every cell."""
    cfg = summary["config"]
    tasks, controllers = cfg["tasks"], cfg["controllers"]
    res = summary["results"]
    lines = [
        f"# Fault campaign ({cfg['trials']} trial(s) per cell, "
        f"seeds {cfg['seed']}..{cfg['seed'] + cfg['trials'] - 1}, "
        f"compliant_hand {summary['version']})",
        "",
        "Non-finite or out-of-limit controller torques, all cells: "
        f"**{summary['nonfinite_or_out_of_limit_total']}**. "
        f"Adaptive gains bounded everywhere: **{summary['all_gains_bounded']}**. "
        f"Runs that ended in an exception: **{summary['errors_total']}**.",
        "",
        "## Condensed: success rate per task (" + ", ".join(tasks) + ")",
        "",
        "| fault | " + " | ".join(controllers) + " |",
        "|---" * (1 + len(controllers)) + "|",
    ]
    for f in cfg["faults"]:
        cells = []
        for c in controllers:
            per = res[f][c]
            cells.append(" ".join(f"{per[t]['success_rate']:.0%}" for t in tasks))
        lines.append(f"| {f} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Every cell",
        "",
        "| fault | controller | task | trials | success | task metric | track RMS [rad] | peak abs tau [N m] "
        "| non-finite / out-of-limit tau | gains bounded (max K_s / bound) | errors |",
        "|---" * 11 + "|",
    ]
    for f in cfg["faults"]:
        for c in controllers:
            for t in tasks:
                e = res[f][c][t]
                gb = "n/a" if e["gains_bounded"] is None else ("yes" if e["gains_bounded"] else "**NO**")
                if e["max_stiffness_over_bound"] is not None:
                    gb += f" ({e['max_stiffness_over_bound']:.2f})"
                rms = "-" if e["tracking_rms"] is None else f"{e['tracking_rms']:.3f}"
                lines.append(
                    f"| {f} | {c} | {t} | {e['trials']} | {e['success_rate']:.0%} | "
                    f"{e['task_metric']} {_fmt_metric(e.get('task_kind'), e['task_metric_mean'])} | {rms} | "
                    f"{e['peak_tau']:.2f} | {e['nonfinite_torques']} / {e['out_of_limit_torques']} | {gb} | "
                    f"{e['errors']} |"
                )
    lines += ["", "## Faults", ""]
    for n, d in summary["faults"].items():
        lines.append(f"- `{n}` ({d['kind']}): {d['description']}")
    return "\n".join(lines) + "\n"
