"""``compliant-hand faults``: the fault-injection campaign (its engine is campaigns.faults)."""

from __future__ import annotations

import argparse
from pathlib import Path

from compliant_hand.cli.common import add_workers, controllers_arg, csv, out_dir, positive_int, tasks_arg
from compliant_hand.cli.executor import add_executor_arguments, executor_from_args
from compliant_hand.exceptions import CompliantHandError


def _cmd_faults(args: argparse.Namespace) -> int:
    from compliant_hand.campaigns.faults import run_campaign
    from compliant_hand.faults import FAULTS

    if args.list:
        for name, f in FAULTS.items():
            print(f"{name:<18} {f.kind:<10} {f.description}")
        return 0
    faults = list(FAULTS) if args.faults in (None, "all") else csv(args.faults)
    unknown = [f for f in faults if f not in FAULTS]
    if unknown or not faults:
        raise CompliantHandError(
            f"unknown fault {unknown[0]!r}; valid: {', '.join(FAULTS)}" if unknown else "no faults given"
        )
    summary = run_campaign(
        args.tasks,
        args.controllers,
        faults,
        args.trials,
        args.out,
        seed=args.seed,
        workers=args.workers,
        executor=executor_from_args(args),
        progress=not args.quiet,
    )
    out = Path(args.out)
    print(f"report: {out / 'faults.md'}, {out / 'faults.json'}")
    print(
        f"non-finite/out-of-limit torques: {summary['nonfinite_or_out_of_limit_total']}; "
        f"adaptive gains bounded: {summary['all_gains_bounded']}; "
        f"runs with exceptions: {summary['errors_total']}"
    )
    return 0


def register(sub) -> None:
    """Add ``faults`` to the ``compliant-hand`` parser."""
    p = sub.add_parser("faults", help="fault-injection campaign: fault x controller x task x trials")
    p.add_argument(
        "--tasks",
        type=tasks_arg,
        default="all",
        metavar="TASKS",
        help="comma list of tasks (registered names or scenario .yaml files), or 'all'",
    )
    p.add_argument(
        "--controllers",
        type=controllers_arg,
        default="adaptive,fixed,position",
        metavar="LIST",
        help="comma list of controllers",
    )
    p.add_argument(
        "--faults", default=None, metavar="LIST", help="comma list of fault names (default: all; see --list)"
    )
    p.add_argument("--trials", type=positive_int, default=2, metavar="N", help="trials (seeds) per condition")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="first trial seed; trial k uses seed S+k")
    p.add_argument(
        "--out",
        type=out_dir,
        default="out/faults",
        metavar="DIR",
        help="output folder, created if missing (a rerun resumes from the finished runs in it)",
    )
    add_workers(p)
    add_executor_arguments(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--list", action="store_true", help="list the fault conditions and exit")
    p.set_defaults(func=_cmd_faults)
