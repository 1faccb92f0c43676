"""``compliant-hand tasks | run | compare | demo``."""

from __future__ import annotations

import argparse
from pathlib import Path

DEMO_TRIALS = 2
SOURCE_HELP = (
    "scripted: the TeachNet-like perturbed demonstrator; "
    "teachnet: the demonstrator's hand rendered and read by TeachNet"
)


def _csv(value: str) -> list[str]:
    return [v.strip() for v in value.split(",") if v.strip()]


def _tasks_arg(value: str) -> list[str]:
    from compliant_hand.scenarios import ALL_TASKS

    return list(ALL_TASKS) if value == "all" else _csv(value)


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


def _cmd_run(args: argparse.Namespace) -> int:
    from compliant_hand.experiment import compare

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
    from compliant_hand.experiment import compare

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
    args.tasks = _tasks_arg("all")
    args.controllers = ["adaptive", "fixed", "position"]
    args.trials = args.trials or DEMO_TRIALS
    args.seed = 0
    args.coupling = "none"
    args.source = "scripted"
    return _cmd_compare(args)


def _common(p: argparse.ArgumentParser, out: str) -> None:
    p.add_argument("--out", default=out, help="output folder (resumes if it holds finished episodes)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")


def _trial_options(p: argparse.ArgumentParser, *, trials: int, out: str) -> None:
    p.add_argument("--trials", type=int, default=trials)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--coupling", default="none", choices=["none", "j0"])
    p.add_argument("--source", default="scripted", choices=["scripted", "teachnet"], help=SOURCE_HELP)
    _common(p, out)


def register(sub) -> None:
    """Add the task commands to the ``compliant-hand`` parser."""
    p = sub.add_parser("tasks", help="list the registered task scenarios")
    p.set_defaults(func=_cmd_tasks)

    p = sub.add_parser("run", help="run trials of one task with one controller")
    p.add_argument("task")
    p.add_argument("--controller", default="adaptive", choices=["adaptive", "fixed", "position"])
    _trial_options(p, trials=1, out="out/run")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("compare", help="tasks x controllers x trials, with summary and figures")
    p.add_argument("--tasks", type=_tasks_arg, default=_tasks_arg("all"), help="comma list or 'all'")
    p.add_argument("--controllers", type=_csv, default=["adaptive", "fixed", "position"])
    _trial_options(p, trials=10, out="out/compare")
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("demo", help="the README's main job: the full comparison with few trials")
    p.add_argument("--trials", type=int, default=None, help=f"trials per condition (default {DEMO_TRIALS})")
    _common(p, "out/demo")
    p.set_defaults(func=_cmd_demo)
