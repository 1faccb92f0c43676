"""``compliant-hand tasks | run | compare | demo | sweep``."""

from __future__ import annotations

import argparse
from pathlib import Path

from compliant_hand.cli.common import add_workers, csv, tasks_arg

DEMO_TRIALS = 2
CONTROLLERS = ("adaptive", "fixed", "position")
SOURCE_HELP = (
    "scripted: the TeachNet-like perturbed demonstrator; "
    "teachnet: the demonstrator's hand rendered and read by TeachNet (vision extra)"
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
    return 0


def _check_source(source: str) -> None:
    if source == "teachnet":
        from compliant_hand.cli.common import require_extra

        require_extra("vision", "--source teachnet")


def _cmd_run(args: argparse.Namespace) -> int:
    from compliant_hand.campaigns.compare import compare

    _check_source(args.source)
    summary = compare(
        [args.task],
        [args.controller],
        args.trials,
        args.out,
        seed=args.seed,
        workers=args.workers,
        coupling=args.coupling,
        figures=False,
        source=args.source,
    )
    entry = summary["tasks"][args.task][args.controller]
    print(
        f"{args.task} / {args.controller} / source {args.source}: "
        f"success {entry['success_rate']:.0%} over {entry['trials']} trials"
    )
    for k, v in sorted(entry["metrics"].items()):
        print(f"  {k:<22} {v['mean']:.4g} ± {v['std']:.2g}")
    print(f"episode logs under {Path(args.out) / 'episodes'}")
    return 0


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

    result = sweep(args.tasks, args.trials, args.out, workers=args.workers)
    print(result["table"])
    print(f"report: {Path(args.out) / 'sweep.md'}, {Path(args.out) / 'sweep.json'}")
    return 0


def _out(p: argparse.ArgumentParser, out: str) -> None:
    p.add_argument("--out", default=out, help="output folder (resumes if it holds finished episodes)")
    add_workers(p)


def _trial_options(p: argparse.ArgumentParser, *, trials: int, out: str) -> None:
    p.add_argument("--trials", type=int, default=trials, help="trials (seeds) per condition")
    p.add_argument("--seed", type=int, default=0, help="first trial seed")
    p.add_argument("--coupling", default="none", choices=["none", "j0"], help="plant actuation")
    p.add_argument("--source", default="scripted", choices=["scripted", "teachnet"], help=SOURCE_HELP)
    _out(p, out)


def register(sub) -> None:
    """Add the task commands to the ``compliant-hand`` parser."""
    p = sub.add_parser("tasks", help="list the registered task scenarios")
    p.set_defaults(func=_cmd_tasks)

    p = sub.add_parser("run", help="run trials of one task with one controller")
    p.add_argument("task", help="a registered task name or a scenario YAML file")
    p.add_argument("--controller", default="adaptive", choices=CONTROLLERS)
    _trial_options(p, trials=1, out="out/run")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("compare", help="tasks x controllers x trials, with summary and figures")
    p.add_argument("--tasks", type=tasks_arg, default=tasks_arg("all"), help="comma list or 'all'")
    p.add_argument("--controllers", type=csv, default=list(CONTROLLERS), help="comma list")
    _trial_options(p, trials=10, out="out/compare")
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("demo", help="the README's main job: the full comparison with few trials")
    p.add_argument("--trials", type=int, default=None, help=f"trials per condition (default {DEMO_TRIALS})")
    _out(p, "out/demo")
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser("sweep", help="the gain sweep behind tasks/controllers/*.yaml")
    p.add_argument("--tasks", type=tasks_arg, default=tasks_arg("all"), help="comma list or 'all'")
    p.add_argument("--trials", type=int, default=1, help="seeds per grid point")
    _out(p, "out/sweep")
    p.set_defaults(func=_cmd_sweep)
