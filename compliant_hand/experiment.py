"""Trials × controllers × tasks in a process pool; result files that resume after a kill.

Each finished episode is written atomically to ``DIR/episodes/TASK/CONTROLLER/seed_S.npz``;
a rerun skips episodes whose file exists *and* was made with the same scenario content,
controller config, coupling, source and package version (:func:`run_key`), so an
interrupted ``compare`` resumes without redoing work, and an edited scenario or config is
never answered with stale episodes. ``summary.json`` and ``summary.md`` are rebuilt from the episode files.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from compliant_hand import __version__
from compliant_hand.assets import tasks_dir
from compliant_hand.controllers.registry import from_config
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.io import atomic_write_json, atomic_write_text
from compliant_hand.parallel import run_jobs
from compliant_hand.rollout import EpisodeLog, run_episode
from compliant_hand.scenarios import ALL_TASKS, load_scenario, make_task
from compliant_hand.scenarios.teachnet_source import make_source

CONTROLLER_NAMES = ("adaptive", "fixed", "position")
SOURCES = ("scripted", "teachnet")
_TASK_CACHE: dict[tuple[str, str], Any] = {}


def controller_config(name: str, config_dir: Path | None = None) -> dict:
    """Parameters of controller ``name`` from ``tasks/controllers/NAME.yaml`` (safe YAML)."""
    path = (config_dir or tasks_dir() / "controllers") / f"{name}.yaml"
    if not path.is_file():
        raise InvalidParameterError(
            f"no controller config {path}; controllers: {', '.join(CONTROLLER_NAMES)}"
        )
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise InvalidParameterError(f"{path}: invalid controller config YAML: {exc}") from None
    if not isinstance(data, dict):
        raise InvalidParameterError(f"{path}: expected a mapping of controller parameters")
    return data


def episode_path(out: Path, task: str, controller: str, seed: int, source: str = "scripted") -> Path:
    """Where one episode's log lives (``episodes/[SOURCE/]TASK/CONTROLLER/seed_S.npz``)."""
    base = out / "episodes" if source == "scripted" else out / "episodes" / source
    return base / task / controller / f"seed_{seed}.npz"


def run_key(task_name: str, controller: str, coupling: str, source: str) -> str:
    """What an episode file must have been made with to be reused on resume.

    The scenario's content hash, the controller's config file, the coupling, the target
    source (with the TeachNet weights' hash) and the package version: an episode made with
    anything else is run again.
    """
    spec_hash = load_scenario(task_name).content_hash()
    config = json.dumps(controller_config(controller), sort_keys=True)
    key = f"{__version__}|{task_name}:{spec_hash}|{controller}:{config}|{coupling}|{source}"
    if source == "teachnet":  # the network's weights are part of the source
        from compliant_hand.vision.teachnet import SHIPPED

        key += ":" + hashlib.sha256(Path(SHIPPED).read_bytes()).hexdigest()[:16]
    return key


def _episode_is_current(path: Path, key: str) -> bool:
    if not path.is_file():
        return False
    try:
        with np.load(path, allow_pickle=False) as archive:
            header = json.loads(str(archive["header"]))
    except (OSError, ValueError, KeyError):
        return False  # unreadable or from an older layout: run it again
    return header.get("meta", {}).get("run_key") == key


def _run_one(job: tuple[str, str, int, str, str, str]) -> tuple[str, str, int, dict]:
    task_name, controller, seed, out, coupling, source = job
    key = (task_name, coupling)
    if key not in _TASK_CACHE:  # one compiled scene per worker process
        _TASK_CACHE[key] = make_task(task_name, coupling=coupling)
    task = _TASK_CACHE[key]
    ctrl = from_config(controller, task.hand, controller_config(controller))
    log = run_episode(task, ctrl, seed, target_source=make_source(source, task, seed))
    log.meta["run_key"] = run_key(task_name, controller, coupling, source)
    log.save(episode_path(Path(out), task_name, controller, seed, source))
    return task_name, controller, seed, log.metrics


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
) -> list[tuple[str, str, int]]:
    """Run every missing episode; return the (task, controller, seed) triples that exist afterwards.

    ``source`` is the target source: ``"scripted"`` (the TeachNet-like perturbed demonstrator)
    or ``"teachnet"`` (the demonstrator drives the human hand model, rendered and read by the
    shipped TeachNet; needs the ``vision`` extra).
    """
    if source not in SOURCES:
        raise InvalidParameterError(f"unknown target source {source!r}; valid: {', '.join(SOURCES)}")
    out = Path(out)
    for t in tasks:
        if t not in ALL_TASKS:
            raise InvalidParameterError(f"unknown task {t!r}; tasks: {', '.join(ALL_TASKS)}")
    for c in controllers:
        controller_config(c)
    jobs: list[tuple[str, str, int]] = []
    done: list[tuple[str, str, int]] = []
    for t in tasks:
        for c in controllers:
            key = run_key(t, c, coupling, source)
            for s in range(seed, seed + trials):
                current = _episode_is_current(episode_path(out, t, c, s, source), key)
                (done if current else jobs).append((t, c, s))
    payload = [(t, c, s, str(out), coupling, source) for t, c, s in jobs]
    run_jobs(
        _run_one,
        payload,
        workers=workers,
        progress=progress,
        desc=f"{len(done)} done, running",
        unit="episode",
    )
    return [(t, c, s) for t in tasks for c in controllers for s in range(seed, seed + trials)]


def summarise(
    out: str | Path, episodes: Sequence[tuple[str, str, int]], config: dict, source: str = "scripted"
) -> dict:
    """Build ``summary.json`` / ``summary.md`` from the episode files."""
    out = Path(out)
    tasks: dict[str, dict] = {}
    for t, c, s in episodes:
        log = EpisodeLog.load(episode_path(out, t, c, s, source))
        entry = tasks.setdefault(t, {}).setdefault(c, {"trials": 0, "_m": {}})
        entry["trials"] += 1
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


TABLE_METRICS = (
    ("success_rate", "success", "{:.0%}"),
    ("tracking_rms", "track RMS [rad]", "{:.3f}"),
    ("max_contact_force", "max F [N]", "{:.2f}"),
    ("mean_contact_force", "mean F [N]", "{:.2f}"),
    ("peak_tau", "peak |τ| [N m]", "{:.2f}"),
)
TASK_METRIC = {
    "hold": ("hold_time", "hold [s]"),
    "door": ("door_angle_max", "door max [rad]"),
    "cap": ("cap_angle_max", "cap max [rad]"),
    "touch": ("contact_dispersion", "dispersion [mm]"),
}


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
            task_cell = ""
            for name in ("hold_time", "door_angle_max", "cap_angle_max", "contact_dispersion", "slip_events"):
                if name in e["metrics"]:
                    m = e["metrics"][name]
                    scale = 1000.0 if name == "contact_dispersion" else 1.0
                    unit = {"hold_time": "s", "contact_dispersion": "mm", "slip_events": ""}.get(name, "rad")
                    task_cell += f"{name} {m['mean'] * scale:.3g}±{m['std'] * scale:.2g} {unit}; "
            lines.append(
                f"| {t} | {c} | {e['trials']} | " + " | ".join(cells) + f" | {task_cell.rstrip('; ')} |"
            )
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
) -> dict:
    """Run (or resume) the comparison and write summary.json, summary.md and the figures.

    With ``source="teachnet"`` the files are ``summary_teachnet.*`` and ``figures_teachnet/``.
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
            print(f"figures skipped ({exc}); install compliant_hand[viz]")
        else:
            write_figures(Path(out), episodes, source)
    return summary
