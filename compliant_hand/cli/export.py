"""``compliant-hand export RUN_DIR --format hdf5|lerobot --out PATH`` (the ``export`` extra)."""

from __future__ import annotations

import argparse

from compliant_hand.cli.common import csv


def _cmd_export(args: argparse.Namespace) -> int:
    from compliant_hand.export import export

    summary = export(
        args.run_dir,
        args.format,
        args.out,
        task=args.task,
        controllers=csv(args.controllers) if args.controllers else None,
        scene=not args.no_scene,
        overwrite=args.overwrite,
        reward_hz=args.reward_hz,
    )
    print(
        f"{summary['episodes']} episodes ({summary['frames']} frames) of {summary['task']} "
        f"[{', '.join(summary['controllers'])}] -> {summary['out']} ({summary['format']})"
    )
    return 0


def register(sub) -> None:
    """Add ``export`` to the ``compliant-hand`` parser."""
    p = sub.add_parser(
        "export",
        help="episode logs of a run/compare folder as a dataset: HDF5 (robomimic) or LeRobot v3",
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="a folder holding episode logs (e.g. out/compare)")
    p.add_argument("--format", required=True, choices=("hdf5", "lerobot"), help="dataset layout")
    p.add_argument("--out", required=True, help="the .hdf5 file, or the LeRobot dataset folder")
    p.add_argument(
        "--task",
        default=None,
        help="the task to export (default: the only task in RUN_DIR; needed when it holds several)",
    )
    p.add_argument("--controllers", default=None, help="comma list of controllers (default: all)")
    p.add_argument("--no-scene", action="store_true", help="HDF5: leave out the scene's MJCF (model_file)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    p.add_argument(
        "--reward-hz", type=float, default=10.0, help="rate of the progress reward in the data [Hz]"
    )
    p.set_defaults(func=_cmd_export)
