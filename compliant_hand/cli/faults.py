"""``compliant-hand faults``: the fault-injection campaign (its engine is campaigns.faults)."""

from __future__ import annotations

import argparse
from pathlib import Path

from compliant_hand.cli.common import add_workers, csv


def _cmd_faults(args: argparse.Namespace) -> int:
    from compliant_hand.campaigns.faults import run_campaign
    from compliant_hand.faults import FAULTS
    from compliant_hand.scenarios import ALL_TASKS

    if args.list:
        for name, f in FAULTS.items():
            print(f"{name:<18} {f.kind:<10} {f.description}")
        return 0
    tasks = list(ALL_TASKS) if args.tasks == "all" else csv(args.tasks)
    faults = list(FAULTS) if args.faults in (None, "all") else csv(args.faults)
    summary = run_campaign(
        tasks,
        csv(args.controllers),
        faults,
        args.trials,
        args.out,
        seed=args.seed,
        workers=args.workers,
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
    p.add_argument("--tasks", default="all", help="comma list or 'all'")
    p.add_argument("--controllers", default="adaptive,fixed,position")
    p.add_argument("--faults", default=None, help="comma list of fault names (default: all; see --list)")
    p.add_argument("--trials", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="out/faults", help="output folder (resumes if it holds finished runs)")
    add_workers(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--list", action="store_true", help="list the fault conditions and exit")
    p.set_defaults(func=_cmd_faults)
