"""``compliant-hand tasks | run | compare | demo | sweep``.

A task is a registered name (``compliant-hand tasks``) or the path of a scenario YAML
file (its ``scene:`` next to it); results are filed under the name written in the file.

``run`` adds to its folder: every ``run`` into the same ``--out`` is recorded in
``run_conditions.json`` and ``summary.md`` / ``summary.json`` are rebuilt from every
recorded condition whose episodes are still current (same scenario content, controller
configuration, coupling and package version), so a second ``run`` with another
controller or task adds a row instead of replacing the report.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from compliant_hand.cli.common import (
    add_workers,
    controller_arg,
    controllers_arg,
    out_dir,
    positive_int,
    task_arg,
    tasks_arg,
)
from compliant_hand.cli.executor import add_executor_arguments, executor_from_args
from compliant_hand.exceptions import CompliantHandError

DEMO_TRIALS = 2
CONTROLLERS = ("adaptive", "fixed", "position")
#: The target sources a campaign can run (``compliant_hand.campaigns.compare.CAMPAIGN_SOURCES``).
CAMPAIGN_SOURCES = ("scripted", "teachnet")
#: The record of the conditions ``run`` wrote into a folder.
RUN_RECORD = "run_conditions.json"
_SAME = ("task", "controller", "source")  # what makes a condition of the record
TASK_HELP = "a registered task (see `compliant-hand tasks`) or the path of a scenario .yaml file"
TASKS_HELP = "comma list of tasks (registered names or scenario .yaml files), or 'all' (the registered ones)"
SOURCE_HELP = (
    "where the joint targets come from: 'scripted' = the scenario's demonstrator with TeachNet-like "
    "bias, noise, frame rate and latency (its teleop: block); 'teachnet' = the demonstrator's hand "
    "rendered as a depth image of a human hand and read by the shipped TeachNet (vision extra). "
    "A live depth camera is `teleop --source teachnet-camera`"
)


def _cmd_tasks(args: argparse.Namespace) -> int:
    from compliant_hand.scenarios import ALL_TASKS, load_scenario

    print(f"{'task':<16} {'kind':<6} {'duration':>8}  {'fingers':<16} file")
    for name in ALL_TASKS:
        spec = load_scenario(name)
        print(
            f"{name:<16} {spec.success['kind']:<6} {spec.duration:>7.1f}s  "
            f"{','.join(spec.fingers):<16} {spec.path.name}"
        )
    print("a scenario .yaml file works wherever a task is asked (copy one of these and edit it)")
    return 0


def _check_source(source: str) -> None:
    if source == "teachnet":
        from compliant_hand.cli.common import require_extra

        require_extra("vision", "--source teachnet")


# ---------------------------------------------------------------------------- run
def _read_record(out: Path, summary_json: Path) -> dict:
    """The conditions recorded in ``out``, plus those of a summary by ``compare`` (or an older ``run``)."""
    path = out / RUN_RECORD
    record: dict = {"conditions": []}
    if path.is_file():
        try:
            record = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise CompliantHandError(
                f"{path} is unreadable ({exc}); delete it or use another --out"
            ) from None
        if not isinstance(record, dict) or not isinstance(record.get("conditions"), list):
            raise CompliantHandError(f"{path} is not a run record; delete it or use another --out")
    try:
        cfg = json.loads(summary_json.read_text())["config"]
        adopted = [
            {
                "task": t,
                "controller": c,
                "seed": cfg["seed"],
                "trials": cfg["trials"],
                "source": cfg["source"],
            }
            for t in cfg["tasks"]
            for c in cfg["controllers"]
        ]
        record.setdefault("coupling", cfg["coupling"])
    except (OSError, ValueError, KeyError, TypeError):
        adopted = []
    files = {c["task"]: c["file"] for c in record["conditions"] if c.get("file")}
    known = {(c["task"], c["controller"], c["source"]) for c in record["conditions"]}
    for cond in adopted:
        if (cond["task"], cond["controller"], cond["source"]) not in known:
            record["conditions"].append(dict(cond, file=files.get(cond["task"])))
    return record


def _current_episodes(out: Path, cond: dict, coupling: str) -> tuple[list, int]:
    """A condition's (task, controller, seed) whose files hold the current run key, and how many do not."""
    from compliant_hand.results import episode_path, run_key, stored_run_key
    from compliant_hand.scenarios import scenario_files, task_key

    task, controller, source = cond["task"], cond["controller"], cond["source"]
    try:
        if cond.get("file") and task not in scenario_files():
            task_key(cond["file"])
        key = run_key(task, controller, coupling, source)
    except CompliantHandError:
        return [], int(cond["trials"])  # the scenario file or controller is gone
    seeds = range(int(cond["seed"]), int(cond["seed"]) + int(cond["trials"]))
    found = [
        (task, controller, s)
        for s in seeds
        if stored_run_key(episode_path(out, task, controller, s, source)) == key
    ]
    return found, len(seeds) - len(found)


def _cmd_run(args: argparse.Namespace) -> int:
    from compliant_hand import __version__
    from compliant_hand.campaigns.compare import run_trials, summarise
    from compliant_hand.controllers.registry import controller_config
    from compliant_hand.io import atomic_write_json
    from compliant_hand.scenarios import ALL_TASKS, scenario_path

    _check_source(args.source)
    out = Path(args.out)
    stem = "summary" if args.source == "scripted" else f"summary_{args.source}"
    record = _read_record(out, out / f"{stem}.json")
    coupling = record.get("coupling", args.coupling)
    if coupling != args.coupling:
        raise CompliantHandError(
            f"{out} holds runs with --coupling {coupling}; episodes with --coupling {args.coupling} "
            "would overwrite them: use another --out"
        )
    file = None if args.task in ALL_TASKS else str(scenario_path(args.task).resolve())
    this = {"task": args.task, "controller": args.controller, "seed": args.seed, "trials": args.trials}
    this.update(source=args.source, file=file)
    same = [i for i, c in enumerate(record["conditions"]) if all(c.get(k) == this[k] for k in _SAME)]
    conditions = list(record["conditions"])
    if same:  # this condition again (maybe other seeds): in its place in the report
        conditions[same[0]] = this
    else:
        conditions.append(this)
    run_trials(
        [args.task],
        [args.controller],
        args.trials,
        out,
        seed=args.seed,
        workers=args.workers,
        executor=executor_from_args(args),
        coupling=args.coupling,
        source=args.source,
    )
    atomic_write_json(out / RUN_RECORD, {"coupling": args.coupling, "conditions": conditions})
    episodes, stale = [], []
    for cond in (c for c in conditions if c["source"] == args.source):
        found, missing = _current_episodes(out, cond, args.coupling)
        episodes += found
        if missing:
            stale.append(f"{cond['task']}/{cond['controller']} ({missing} of {cond['trials']})")
    tasks = list(dict.fromkeys(t for t, _, _ in episodes))
    controllers = list(dict.fromkeys(c for _, c, _ in episodes))
    first = min(s for _, _, s in episodes)
    config = {
        "version": __version__,
        "tasks": tasks,
        "controllers": {c: controller_config(c) for c in controllers},
        "trials": max(s for _, _, s in episodes) - first + 1,
        "seed": first,
        "source": args.source,
        "coupling": args.coupling,
    }
    summary = summarise(out, episodes, config, args.source)
    entry = summary["tasks"][args.task][args.controller]
    print(
        f"{args.task} / {args.controller} / source {args.source}: "
        f"success {entry['success_rate']:.0%} over {entry['trials']} trials"
    )
    for k, v in sorted(entry["metrics"].items()):
        print(f"  {k:<22} {v['mean']:.4g} ± {v['std']:.2g}")
    rows = sum(len(per) for per in summary["tasks"].values())
    print(f"episode logs under {out / 'episodes'}; {out / (stem + '.md')}: {rows} condition(s)")
    if stale:
        print(
            "left out of the summary (made with another scenario, controller config, coupling or "
            f"version; run them again): {', '.join(stale)}"
        )
    return 0


# ---------------------------------------------------------------------------- compare, demo, sweep
def _cmd_compare(args: argparse.Namespace) -> int:
    from compliant_hand.campaigns.compare import compare

    _check_source(args.source)
    compare(
        args.tasks,
        args.controllers,
        args.trials,
        args.out,
        seed=args.seed,
        workers=args.workers,
        executor=executor_from_args(args),
        coupling=args.coupling,
        source=args.source,
    )
    suffix = "" if args.source == "scripted" else f"_{args.source}"
    out = Path(args.out)
    print((out / f"summary{suffix}.md").read_text())
    md, js, figs = out / f"summary{suffix}.md", out / f"summary{suffix}.json", out / f"figures{suffix}"
    print(f"report: {md}, {js}, figures in {figs}")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    args.tasks = tasks_arg("all")
    args.controllers = list(CONTROLLERS)
    args.trials = args.trials or DEMO_TRIALS
    args.seed = 0
    args.coupling = "none"
    args.source = "scripted"
    return _cmd_compare(args)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from compliant_hand.campaigns.sweep import sweep

    result = sweep(args.tasks, args.trials, args.out, workers=args.workers, executor=executor_from_args(args))
    print(result["table"])
    print(f"report: {Path(args.out) / 'sweep.md'}, {Path(args.out) / 'sweep.json'}")
    return 0


def _out(p: argparse.ArgumentParser, out: str) -> None:
    p.add_argument(
        "--out",
        type=out_dir,
        default=out,
        metavar="DIR",
        help="output folder, created if missing (a rerun resumes from the finished episodes in it)",
    )
    add_workers(p)
    add_executor_arguments(p)


def _trial_options(p: argparse.ArgumentParser, *, trials: int, out: str) -> None:
    p.add_argument(
        "--trials", type=positive_int, default=trials, metavar="N", help="trials (seeds) per condition"
    )
    p.add_argument("--seed", type=int, default=0, metavar="S", help="first trial seed; trial k uses seed S+k")
    p.add_argument(
        "--coupling",
        default="none",
        choices=["none", "j0"],
        help=(
            "plant actuation: 'none' = one motor per joint; 'j0' = one motor per J0 tendon "
            "(J1+J2 of FF, MF, RF, LF) as on the real Shadow hand"
        ),
    )
    p.add_argument("--source", default="scripted", choices=CAMPAIGN_SOURCES, help=SOURCE_HELP)
    _out(p, out)


def register(sub) -> None:
    """Add the task commands to the ``compliant-hand`` parser."""
    p = sub.add_parser("tasks", help="list the registered task scenarios")
    p.set_defaults(func=_cmd_tasks)

    p = sub.add_parser(
        "run", help="run trials of one task with one controller (adds to the summary in --out)"
    )
    p.add_argument("task", type=task_arg, help=TASK_HELP)
    p.add_argument(
        "--controller", type=controller_arg, default="adaptive", help=f"controller: {', '.join(CONTROLLERS)}"
    )
    _trial_options(p, trials=1, out="out/run")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("compare", help="tasks x controllers x trials, with summary and figures")
    p.add_argument("--tasks", type=tasks_arg, default="all", metavar="TASKS", help=TASKS_HELP)
    p.add_argument(
        "--controllers",
        type=controllers_arg,
        default=",".join(CONTROLLERS),
        metavar="LIST",
        help="comma list of controllers",
    )
    _trial_options(p, trials=10, out="out/compare")
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("demo", help="the README's main job: the full comparison with few trials")
    p.add_argument(
        "--trials",
        type=positive_int,
        default=None,
        metavar="N",
        help=f"trials per condition (default: {DEMO_TRIALS})",
    )
    _out(p, "out/demo")
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser("sweep", help="the gain sweep behind tasks/controllers/*.yaml")
    p.add_argument("--tasks", type=tasks_arg, default="all", metavar="TASKS", help=TASKS_HELP)
    p.add_argument("--trials", type=positive_int, default=1, metavar="N", help="seeds per grid point")
    _out(p, "out/sweep")
    p.set_defaults(func=_cmd_sweep)
