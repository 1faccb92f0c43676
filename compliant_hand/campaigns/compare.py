"""``compare``: tasks × controllers × trials, with result files that resume after a kill.

Each finished episode is written atomically to ``DIR/episodes/[SOURCE/]TASK/CONTROLLER/seed_S.npz``
(:func:`~compliant_hand.results.episode_path`); a rerun skips episodes whose file carries
the current run key (:func:`~compliant_hand.results.run_key`). ``summary.json`` and
``summary.md`` (``summary_SOURCE.*`` for a non-scripted source) are rebuilt from the
episode files, and the figures are drawn from them.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from compliant_hand import __version__
from compliant_hand.campaigns.grid import (
    cached_task,
    load_controller_config,
    ship_controller_config,
    ship_scenario,
    ship_weights,
    split_done,
)
from compliant_hand.controllers.registry import controller_config, from_config
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.executors import Executor, execute
from compliant_hand.io import atomic_write_json, atomic_write_text
from compliant_hand.results import EpisodeLog, episode_path, run_key
from compliant_hand.rollout import run_episode
from compliant_hand.scenarios import load_scenario
from compliant_hand.scenarios.success import SUCCESS_KINDS
from compliant_hand.targets import SOURCES, make_source

#: The comparison's controllers, in report order.
CONTROLLER_NAMES = ("adaptive", "fixed", "position")
#: The sources a campaign can run (the live-only ``teachnet-camera`` and ``replay`` are not).
CAMPAIGN_SOURCES = ("scripted", "teachnet")

Episode = tuple[str, str, int]  # (task, controller, seed)


def _run_one(job: tuple) -> EpisodeLog:
    """One episode on any executor: the files it needs arrive shipped; the driver saves the log."""
    _task_name, controller, seed, coupling, source, scenario, config, weights = job
    task = cached_task(scenario, coupling)
    ctrl = from_config(controller, task.hand, load_controller_config(config))
    checkpoint = weights.path() if weights is not None else None
    return run_episode(task, ctrl, make_source(source, task, seed=seed, checkpoint=checkpoint), seed=seed)


def check_grid(tasks: Sequence[str], controllers: Sequence[str], trials: int, source: str) -> None:
    """Refuse an empty or unknown grid before anything runs (names every bad entry)."""
    if source not in CAMPAIGN_SOURCES:
        known = [s for s in SOURCES if s in CAMPAIGN_SOURCES]
        raise InvalidParameterError(f"unknown campaign source {source!r}; valid: {', '.join(known)}")
    if not tasks:
        raise InvalidParameterError("no tasks given")
    if not controllers:
        raise InvalidParameterError("no controllers given")
    if not (isinstance(trials, int) and trials >= 1):
        raise InvalidParameterError(f"trials must be >= 1, got {trials!r}")
    for t in tasks:
        load_scenario(t)  # UnknownNameError / ScenarioError naming the task
    for c in controllers:
        controller_config(c)


def run_trials(
    tasks: Sequence[str],
    controllers: Sequence[str],
    trials: int,
    out: str | Path,
    *,
    seed: int = 0,
    workers: int | None = None,
    coupling: str = "none",
    progress: bool = True,
    source: str = "scripted",
    executor: str | Executor | None = None,
    ray_address: str | None = None,
) -> list[Episode]:
    """Run every missing episode; return the (task, controller, seed) triples that exist afterwards.

    ``source`` is the target source: ``"scripted"`` (the TeachNet-like perturbed demonstrator)
    or ``"teachnet"`` (the demonstrator's hand rendered and read by the shipped TeachNet;
    needs the ``vision`` extra). ``executor`` is ``"serial"``, ``"process"`` (default) or
    ``"ray"`` (with ``ray_address``), see :func:`~compliant_hand.executors.make_executor`;
    every episode is saved here, by the driver, as it arrives.
    """
    check_grid(tasks, controllers, trials, source)
    out = Path(out)
    grid = [(t, c, s) for t in tasks for c in controllers for s in range(seed, seed + trials)]
    keys = {(t, c): run_key(t, c, coupling, source) for t in tasks for c in controllers}
    todo, done = split_done(
        grid, lambda e: episode_path(out, e[0], e[1], e[2], source), lambda e: keys[e[0], e[1]]
    )
    # Longest episodes first (the scenario's duration): the pool's last jobs are short ones, so
    # no worker is left running a long episode alone at the end.
    duration = {t: load_scenario(t).duration for t in {e[0] for e in todo}}
    todo = sorted(todo, key=lambda e: -duration[e[0]])  # stable: grid order among equals
    scenarios = {t: ship_scenario(t) for t in {e[0] for e in todo}}
    configs = {c: ship_controller_config(c) for c in {e[1] for e in todo}}
    weights = None
    if source.startswith("teachnet") and todo:
        from compliant_hand.vision.teachnet import SHIPPED

        weights = ship_weights(SHIPPED)
    payload = [(t, c, s, coupling, source, scenarios[t], configs[c], weights) for t, c, s in todo]

    def save(job: tuple, log: EpisodeLog) -> None:
        t, c, s = job[:3]
        log.meta["run_key"] = keys[t, c]
        log.save(episode_path(out, t, c, s, source))

    execute(
        _run_one,
        payload,
        workers=workers,
        progress=progress,
        what="episodes",
        done=len(done),
        executor=executor,
        ray_address=ray_address,
        on_result=save,
    )
    return grid


def summarise(out: str | Path, episodes: Sequence[Episode], config: dict, source: str = "scripted") -> dict:
    """Build ``summary.json`` / ``summary.md`` from the episode files."""
    out = Path(out)
    tasks: dict[str, dict] = {}
    for t, c, s in episodes:
        log = EpisodeLog.load(episode_path(out, t, c, s, source))
        entry = tasks.setdefault(t, {}).setdefault(c, {"trials": 0, "_m": {}})
        entry["trials"] += 1
        entry["kind"] = log.meta["task"]["success"]["kind"]
        for name, value in log.metrics.items():
            entry["_m"].setdefault(name, []).append(value)
    for per in tasks.values():
        for entry in per.values():
            values = entry.pop("_m")
            entry["success_rate"] = float(np.mean(values.get("success", [0.0])))
            entry["metrics"] = {
                k: {"mean": float(np.mean(v)), "std": float(np.std(v))} for k, v in values.items()
            }
    summary = {"tasks": tasks, "config": config}
    stem = "summary" if source == "scripted" else f"summary_{source}"
    atomic_write_json(out / f"{stem}.json", summary)
    atomic_write_text(out / f"{stem}.md", summary_markdown(summary))
    return summary


#: (summary key, column header, format) of the report's common columns.
TABLE_METRICS = (
    ("success_rate", "success", "{:.0%}"),
    ("tracking_rms", "track RMS [rad]", "{:.3f}"),
    ("object_force_max", "object F max [N]", "{:.2f}"),
    ("object_force_mean", "object F mean [N]", "{:.2f}"),
    ("scenery_force_max", "scenery F max [N]", "{:.2f}"),
    ("peak_tau", "peak |τ| [N m]", "{:.2f}"),
)


def _task_cell(entry: dict) -> str:
    """The task's headline metric (and its extras) as ``name mean±std unit; ...``."""
    kind = SUCCESS_KINDS[entry["kind"]]
    parts = []
    for name in (kind.headline, *kind.extra):
        if name in entry["metrics"]:
            m = entry["metrics"][name]
            scale, unit = (kind.scale, kind.unit) if name == kind.headline else (1.0, "")
            parts.append(f"{name} {m['mean'] * scale:.3g}±{m['std'] * scale:.2g} {unit}".rstrip())
    return "; ".join(parts)


def summary_markdown(summary: dict) -> str:
    """The summary as a Markdown table (mean ± std over trials)."""
    lines = [
        "| task | controller | trials | " + " | ".join(h for _, h, _ in TABLE_METRICS) + " | task metric |",
        "|---" * (4 + len(TABLE_METRICS)) + "|",
    ]
    for t, per in summary["tasks"].items():
        for c, e in per.items():
            cells = []
            for key, _, fmt in TABLE_METRICS:
                if key == "success_rate":
                    cells.append(fmt.format(e["success_rate"]))
                else:
                    m = e["metrics"].get(key, {"mean": float("nan"), "std": 0.0})
                    cells.append(f"{fmt.format(m['mean'])} ± {fmt.format(m['std'])}")
            lines.append(f"| {t} | {c} | {e['trials']} | " + " | ".join(cells) + f" | {_task_cell(e)} |")
    cfg = summary["config"]
    lines += [
        "",
        f"compliant_hand {cfg.get('version')}, "
        f"seeds {cfg.get('seed')}..{cfg.get('seed', 0) + cfg.get('trials', 1) - 1}, "
        f"source {cfg.get('source')}, coupling {cfg.get('coupling')}.",
    ]
    return "\n".join(lines) + "\n"


def compare(
    tasks: Sequence[str],
    controllers: Sequence[str],
    trials: int,
    out: str | Path,
    *,
    seed: int = 0,
    workers: int | None = None,
    coupling: str = "none",
    figures: bool = True,
    progress: bool = True,
    source: str = "scripted",
    executor: str | Executor | None = None,
    ray_address: str | None = None,
) -> dict:
    """Run (or resume) the comparison and write summary.json, summary.md and the figures.

    With ``source="teachnet"`` the files are ``summary_teachnet.*`` and ``figures_teachnet/``.
    ``executor`` / ``ray_address``: where the episodes run (see :func:`run_trials`); the
    summary is the same on every executor for the same seeds.
    """
    episodes = run_trials(
        tasks,
        controllers,
        trials,
        out,
        seed=seed,
        workers=workers,
        coupling=coupling,
        progress=progress,
        source=source,
        executor=executor,
        ray_address=ray_address,
    )
    config = {
        "version": __version__,
        "tasks": list(tasks),
        "controllers": {c: controller_config(c) for c in controllers},
        "trials": trials,
        "seed": seed,
        "source": source,
        "coupling": coupling,
    }
    summary = summarise(out, episodes, config, source)
    if figures:
        try:
            from compliant_hand.viz.figures import write_figures
        except ImportError as exc:  # matplotlib missing: the viz extra
            print(f"figures skipped ({exc}); install the viz extra: pip install 'compliant_hand[viz]'")
        else:
            write_figures(Path(out), episodes, source)
    return summary
