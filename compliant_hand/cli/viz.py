"""``compliant-hand teleop`` (the live loop) and ``compliant-hand replay`` (meshcat; ``viz`` extra)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from compliant_hand.cli.common import require_extra
from compliant_hand.exceptions import CompliantHandError
from compliant_hand.viz.colors import QUANTITIES  # what colours the hand links (pure numpy, no meshcat)

SOURCE_HELP = (
    "scripted: the TeachNet-like demonstrator stream; teachnet: the demonstrator rendered and read "
    "by TeachNet; teachnet-camera: a RealSense depth camera read by TeachNet; replay: a recorded "
    "episode's targets (--replay-file)"
)


def _teleop(args: argparse.Namespace) -> int:
    from compliant_hand.controllers.registry import make_controller
    from compliant_hand.pacing import RateLimiter
    from compliant_hand.rollout import LOG_EVERY, run_episode
    from compliant_hand.scenarios import make_task
    from compliant_hand.targets import make_source

    if args.viz:
        require_extra("viz", "teleop --viz")
    if args.source.startswith("teachnet"):
        require_extra("vision", f"--source {args.source}")
    task = make_task(args.task)
    controller = make_controller(args.controller, task.hand)
    source = make_source(
        args.source, task, seed=args.seed, replay_file=args.replay_file, checkpoint=args.checkpoint
    )
    observers = []
    if args.viz:
        from compliant_hand.viz.viewer import HandViewer

        observers.append(HandViewer.for_task(task, serve=True, quantity=args.color_by))
    duration = args.duration
    if duration is None and args.source == "replay":
        duration = min(task.spec.duration, source.duration + task.sim.timestep)
    pacer = RateLimiter(LOG_EVERY * task.sim.timestep) if args.realtime else None
    t0 = time.perf_counter()
    log = run_episode(
        task,
        controller,
        source,
        seed=args.seed,
        observers=observers,
        pacer=pacer,
        duration=duration,
        stop_on_interrupt=True,
    )
    wall = time.perf_counter() - t0
    path = log.save(Path(args.out) / "episode.npz")
    sim_t = log.meta["steps"] * task.sim.timestep
    plot = None
    if not args.no_plots:
        try:
            from compliant_hand.viz.gains_plot import write_gains_plot
        except ImportError:
            print("gains figure skipped: it needs the viz extra (pip install 'compliant_hand[viz]')")
        else:
            plot = write_gains_plot(path)
    status = "interrupted" if log.meta["interrupted"] else "done"
    print(
        f"{status}: {sim_t:.2f} s simulated in {wall:.2f} s wall ({sim_t / max(wall, 1e-9):.2f}x real time)"
    )
    rate = log.meta["realtime"]
    if rate is not None:
        print(
            f"realtime: {rate['missed']} of {rate['ticks']} deadlines missed "
            f"({1e3 * rate['period_s']:.0f} ms period, worst {1e3 * rate['max_late_s']:.1f} ms late)"
        )
    print(f"recording: {path}" + (f"; gains figure: {plot}" if plot else ""))
    if log.metrics:
        print("metrics: " + ", ".join(f"{k}={v:.3g}" for k, v in sorted(log.metrics.items())))
    if args.viz and not args.no_wait:
        print("viewer still running; Ctrl-C to quit")
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 130 if log.meta["interrupted"] else 0


def _replay(args: argparse.Namespace) -> int:
    require_extra("viz", "replay")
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
    from compliant_hand.targets import SOURCES

    p = subparsers.add_parser(
        "teleop", help="live loop: source -> controller -> MuJoCo -> meshcat -> recording"
    )
    p.add_argument("--task", required=True, help="a registered task name or a scenario YAML file")
    p.add_argument("--controller", default="adaptive", help="adaptive, fixed or position")
    p.add_argument("--source", choices=tuple(SOURCES), default="scripted", help=SOURCE_HELP)
    p.add_argument(
        "--replay-file", default=None, help="episode .npz whose q_des is replayed (--source replay)"
    )
    p.add_argument("--checkpoint", default=None, help="TeachNet checkpoint (default: the shipped one)")
    p.add_argument("--viz", action="store_true", help="show the scene in meshcat (server on 127.0.0.1)")
    p.add_argument("--color-by", choices=QUANTITIES, default="stiffness", help="gain that colours the links")
    p.add_argument("--realtime", action="store_true", help="pace to wall time and count missed deadlines")
    p.add_argument("--duration", type=float, default=None, help="seconds (default: the task's)")
    p.add_argument("--seed", type=int, default=0, help="trial seed")
    p.add_argument("--out", required=True, help="folder for episode.npz and episode_gains.png")
    p.add_argument("--no-plots", action="store_true", help="do not draw episode_gains.png")
    p.add_argument("--no-wait", action="store_true", help="with --viz, exit at the end instead of waiting")
    p.set_defaults(func=_teleop)
    r = subparsers.add_parser("replay", help="replay an episode in meshcat or export a standalone HTML file")
    r.add_argument("episode", help="an episode .npz (episode.npz of teleop, or a campaign's seed_S.npz)")
    r.add_argument("--html", default=None, help="write a self-contained HTML file instead of serving")
    r.add_argument("--color-by", choices=QUANTITIES, default="stiffness", help="gain that colours the links")
    r.add_argument("--fps", type=float, default=25.0, help="animation frames per second")
    r.set_defaults(func=_replay)
