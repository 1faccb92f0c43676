"""``compliant-hand teleop`` and ``compliant-hand replay`` (need the ``viz`` extra for --viz / replay)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import meshcat  # noqa: F401  (a missing viz extra hides these commands)

from compliant_hand.exceptions import CompliantHandError


def _teleop(args: argparse.Namespace) -> int:
    from compliant_hand.controllers.registry import make_controller
    from compliant_hand.scenarios import make_task
    from compliant_hand.teleop import make_source, run_teleop
    from compliant_hand.viz.gains_plot import write_gains_plot

    task = make_task(args.task)
    controller = make_controller(args.controller, task.hand)
    source = make_source(
        args.source, task, seed=args.seed, replay_file=args.replay_file, checkpoint=args.checkpoint
    )
    viewer = None
    if args.viz:
        from compliant_hand.viz.viewer import HandViewer

        viewer = HandViewer.for_task(task, serve=True, quantity=args.color_by)
    duration = args.duration
    if duration is None and args.source == "replay":
        duration = min(task.spec.duration, source.duration + task.sim.timestep)
    t0 = time.perf_counter()
    res = run_teleop(
        task,
        controller,
        source,
        duration=duration,
        realtime=args.realtime,
        viewer=viewer,
        out=args.out,
        seed=args.seed,
    )
    wall = time.perf_counter() - t0
    sim_t = res.steps * task.sim.timestep
    plot = write_gains_plot(res.path) if res.path is not None else None
    status = "interrupted" if res.interrupted else "done"
    print(
        f"{status}: {sim_t:.2f} s simulated in {wall:.2f} s wall ({sim_t / max(wall, 1e-9):.2f}x real time)"
    )
    if res.rate is not None:
        print(
            f"realtime: {res.rate['missed']} of {res.rate['ticks']} deadlines missed "
            f"({1e3 * res.rate['period_s']:.0f} ms period, worst {1e3 * res.rate['max_late_s']:.1f} ms late)"
        )
    print(f"recording: {res.path}" + (f"; gains figure: {plot}" if plot else ""))
    if res.log.metrics:
        print("metrics: " + ", ".join(f"{k}={v:.3g}" for k, v in sorted(res.log.metrics.items())))
    if args.viz and not args.no_wait:
        print("viewer still running; Ctrl-C to quit")
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 130 if res.interrupted else 0


def _replay(args: argparse.Namespace) -> int:
    from compliant_hand.viz import replay as R

    path = Path(args.episode)
    if not path.is_file():
        raise CompliantHandError(f"episode file {path} does not exist")
    if args.html:
        out = R.export_html(path, args.html, quantity=args.color_by, fps=args.fps)
        print(
            f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB); open it in a browser (works offline; "
            f"append #t=SECONDS to pin a time)"
        )
        return 0
    R.play_live(path, quantity=args.color_by, fps=args.fps)
    print("replay loaded (time slider: Open Controls -> Animations); Ctrl-C to quit")
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    return 0


def register(subparsers) -> None:
    """Add ``teleop`` and ``replay`` to the ``compliant-hand`` subcommands."""
    from compliant_hand.viz.viewer import QUANTITIES

    p = subparsers.add_parser(
        "teleop", help="live loop: source -> controller -> MuJoCo -> meshcat -> recording"
    )
    p.add_argument("--task", required=True)
    p.add_argument("--controller", default="adaptive")
    p.add_argument("--source", choices=("scripted", "teachnet", "replay"), default="scripted")
    p.add_argument(
        "--replay-file", default=None, help="episode .npz whose q_des is replayed (--source replay)"
    )
    p.add_argument("--checkpoint", default=None, help="TeachNet checkpoint (--source teachnet)")
    p.add_argument("--viz", action="store_true", help="show the scene in meshcat (server on 127.0.0.1)")
    p.add_argument("--color-by", choices=QUANTITIES, default="stiffness")
    p.add_argument("--realtime", action="store_true", help="pace to wall time and count missed deadlines")
    p.add_argument("--duration", type=float, default=None, help="seconds (default: the task's)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="folder for episode.npz and episode_gains.png")
    p.add_argument("--no-wait", action="store_true", help="with --viz, exit at the end instead of waiting")
    p.set_defaults(func=_teleop)
    r = subparsers.add_parser("replay", help="replay an episode in meshcat or export a standalone HTML file")
    r.add_argument("episode")
    r.add_argument("--html", default=None, help="write a self-contained HTML file instead of serving")
    r.add_argument("--color-by", choices=QUANTITIES, default="stiffness")
    r.add_argument("--fps", type=float, default=25.0)
    r.set_defaults(func=_replay)
