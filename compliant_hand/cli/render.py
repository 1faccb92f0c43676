"""``compliant-hand render`` (contact sheets) and ``compliant-hand contact-sweep``."""

from __future__ import annotations

import argparse
from pathlib import Path

from compliant_hand.cli.common import out_dir, out_file, positive_int

CONTROLLERS = ("adaptive", "fixed", "position")


def png_file(value: str) -> str:
    """The contact sheet's file: an output file named ``*.png``."""
    value = out_file(value)
    if Path(value).suffix.lower() != ".png":
        raise argparse.ArgumentTypeError(f"{value}: the contact sheet is a PNG; name a .png file")
    return value


def _size(value: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in value.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, got {value!r}") from None
    if not (32 <= w <= 640 and 32 <= h <= 480):
        raise argparse.ArgumentTypeError(f"tile size must be within 32x32 .. 640x480, got {value!r}")
    return w, h


def _times(value: str) -> list[float]:
    try:
        return [float(v) for v in value.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated times [s], got {value!r}") from None


def _cmd_render(args: argparse.Namespace) -> int:
    from compliant_hand.viz.contact_sheet import render_sheet

    out = Path(args.out or f"out/sheets/{Path(args.task).stem}_{args.controller}_seed{args.seed}.png")
    path = render_sheet(
        args.task,
        out,
        controller=args.controller,
        seed=args.seed,
        instants=args.times,
        size=args.size,
    )
    print(f"contact sheet: {path} ({path.stat().st_size / 1024:.0f} KB)")
    return 0


def _cmd_contact_sweep(args: argparse.Namespace) -> int:
    from compliant_hand.campaigns.contact_sweep import contact_sweep, markdown
    from compliant_hand.cli.common import tasks_arg

    tasks = tasks_arg(args.tasks)
    result = contact_sweep(args.out, tasks=tasks, trials=args.trials, workers=args.workers)
    print(markdown(result))
    print(f"written: {Path(args.out) / 'contact_sweep.md'}, .json, .png")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``render`` (and ``contact-sweep``) to the ``compliant-hand`` subcommands."""
    p = sub.add_parser(
        "render",
        help="contact sheet of a task: 3 views x 4 key instants, fingers coloured, contacts and forces (PNG)",
        description=(
            "Run one episode and render it offscreen with MuJoCo (set MUJOCO_GL=egl or osmesa "
            "without a display): hand links coloured per finger, contacts green on objects and "
            "red on scenery, arrows for the force the hand exerts."
        ),
    )
    p.add_argument("task", help="a registered task or a scenario YAML file")
    p.add_argument("--controller", default="adaptive", choices=CONTROLLERS, help="controller of the episode")
    p.add_argument("--seed", type=int, default=0, help="trial seed of the scripted source")
    p.add_argument(
        "--out", type=png_file, default=None, help="PNG file (default out/sheets/TASK_CONTROLLER_seedS.png)"
    )
    p.add_argument(
        "--times",
        type=_times,
        default=None,
        help="the key instants [s], comma-separated (default: four instants chosen from the task's phases)",
    )
    p.add_argument("--size", type=_size, default=(300, 225), help="tile size WIDTHxHEIGHT (default 300x225)")
    p.set_defaults(func=_cmd_render)

    p = sub.add_parser(
        "contact-sweep",
        help="where position control breaks: contact stiffness x servo bandwidth (position vs adaptive)",
    )
    p.add_argument("--tasks", default="grasp_cube,turn_cap,touch_mouse", help="comma list of tasks")
    p.add_argument("--trials", type=positive_int, default=2, help="seeds per grid point")
    p.add_argument("--workers", type=positive_int, default=None, help="worker processes (default: CPU count)")
    p.add_argument("--out", type=out_dir, default="out/contact_sweep", help="output folder")
    p.set_defaults(func=_cmd_contact_sweep)
