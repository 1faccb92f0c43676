"""``compliant-hand teleop`` (the live loop) and ``compliant-hand replay`` (meshcat; ``viz`` extra).

``teleop`` without ``--viz`` needs neither meshcat nor matplotlib (the gains figure is then
skipped with a note). ``replay`` needs the ``viz`` extra in both modes: the HTML export is
built from meshcat's scene and animation classes. The viewer's server listens on
127.0.0.1 unless ``--host`` says otherwise, and it ends with the command, also when the
command ends by Ctrl-C or SIGTERM.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from compliant_hand.cli.common import (
    load_episode,
    out_dir,
    out_file,
    positive_float,
    require_extra,
    sigterm_as_interrupt,
    task_arg,
)
from compliant_hand.exceptions import CompliantHandError

#: The target sources (``compliant_hand.targets.SOURCES``), without importing them.
SOURCES = ("scripted", "teachnet", "teachnet-camera", "replay")
#: The gains that can colour the links (``compliant_hand.viz.colors.QUANTITIES``).
QUANTITIES = ("stiffness", "damping", "feedforward")
TELEOP_CONTROLLERS = ("adaptive", "fixed", "position")
SOURCE_HELP = (
    "where the joint targets come from: 'scripted' = the scenario's demonstrator with TeachNet-like "
    "noise (no camera, no network); 'teachnet' = the demonstrator's hand RENDERED as a human-hand "
    "depth image and read by the shipped TeachNet (simulated, no camera; vision extra); "
    "'teachnet-camera' = a real RealSense depth camera read by TeachNet (vision + camera extras); "
    "'replay' = the q_des of a recorded episode (--replay-file)"
)
HOST_HELP = (
    "address the viewer's web server listens on; anything but 127.0.0.1/localhost makes the "
    "viewer reachable from the network (a warning is printed)"
)
COLOR_HELP = (
    "gain that colours the links: stiffness K_s [N m/rad], damping K_d [N m s/rad], feedforward v [N m]"
)


def _gains_plot(path: Path) -> Path | None:
    """Draw ``episode_gains.png`` if matplotlib is there; else say it is skipped."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("gains figure skipped: it needs matplotlib, the viz extra (pip install 'compliant_hand[viz]')")
        return None
    from compliant_hand.viz.gains_plot import write_gains_plot

    return write_gains_plot(path)


def _teleop(args: argparse.Namespace) -> int:
    if args.viz:
        require_extra("viz", "teleop --viz")
    if args.source.startswith("teachnet"):
        require_extra("vision", f"--source {args.source}")
    if args.replay_file is not None:
        load_episode(args.replay_file, "--replay-file", needs=("t", "q_des"))
    elif args.source == "replay":
        raise CompliantHandError("--source replay needs a recorded episode: --replay-file EPISODE.npz")
    with sigterm_as_interrupt():
        return _teleop_run(args)


def _teleop_run(args: argparse.Namespace) -> int:
    from compliant_hand.controllers.registry import make_controller
    from compliant_hand.pacing import RateLimiter
    from compliant_hand.rollout import LOG_EVERY, run_episode
    from compliant_hand.scenarios import make_task
    from compliant_hand.targets import make_source

    task = make_task(args.task)
    controller = make_controller(args.controller, task.hand)
    source = make_source(
        args.source, task, seed=args.seed, replay_file=args.replay_file, checkpoint=args.checkpoint
    )
    observers = []
    viewer = None
    if args.viz:
        from compliant_hand.viz.viewer import HandViewer

        viewer = HandViewer.for_task(task, serve=True, quantity=args.color_by, host=args.host)
        observers.append(viewer)
    try:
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
        plot = None if args.no_plots else _gains_plot(path)
        status = "interrupted" if log.meta["interrupted"] else "done"
        print(
            f"{status}: {sim_t:.2f} s simulated in {wall:.2f} s wall "
            f"({sim_t / max(wall, 1e-9):.2f}x real time)"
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
        if viewer is not None and not args.no_wait and not log.meta["interrupted"]:
            print("viewer still running; Ctrl-C to quit", flush=True)
            try:
                while True:
                    time.sleep(1.0)
            except KeyboardInterrupt:
                pass
        return 130 if log.meta["interrupted"] else 0
    finally:
        if viewer is not None:
            viewer.vis.window.close()


def _replay(args: argparse.Namespace) -> int:
    require_extra("viz", "replay")
    log = load_episode(args.episode, "replay")
    from compliant_hand.viz import replay as R

    task = None
    if args.task is not None:
        from compliant_hand.scenarios import make_task

        task = make_task(args.task, coupling=log.meta.get("coupling", "none"))
    else:
        name = log.meta.get("task", {}).get("name")
        from compliant_hand.scenarios import scenario_path

        try:
            scenario_path(str(name))
        except CompliantHandError:
            raise CompliantHandError(
                f"{args.episode} was recorded on task {name!r}, which is not registered; "
                "pass its scenario file: --task FILE.yaml"
            ) from None
    if args.html:
        out = R.export_html(log, args.html, task, quantity=args.color_by, fps=args.fps)
        print(
            f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB); open it in a browser (works offline; "
            f"append #t=SECONDS to pin a time)"
        )
        return 0
    with sigterm_as_interrupt():
        replay = R.play_live(log, task, quantity=args.color_by, fps=args.fps, host=args.host)
        try:
            print("replay loaded (time slider: Open Controls -> Animations); Ctrl-C to quit", flush=True)
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        finally:
            replay.viewer.vis.window.close()
    return 0


def register(subparsers) -> None:
    """Add ``teleop`` and ``replay`` to the ``compliant-hand`` subcommands."""
    p = subparsers.add_parser(
        "teleop", help="live loop: source -> controller -> MuJoCo -> meshcat -> recording"
    )
    p.add_argument(
        "--task",
        type=task_arg,
        required=True,
        help="a registered task (see `compliant-hand tasks`) or the path of a scenario .yaml file",
    )
    p.add_argument(
        "--controller",
        choices=TELEOP_CONTROLLERS,
        default="adaptive",
        help="the controller turning targets into torques",
    )
    p.add_argument("--source", choices=SOURCES, default="scripted", help=SOURCE_HELP)
    p.add_argument(
        "--replay-file",
        default=None,
        metavar="EPISODE.npz",
        help="with --source replay: the episode whose q_des is replayed (default: none)",
    )
    p.add_argument(
        "--checkpoint",
        default=None,
        metavar="FILE",
        help="TeachNet .safetensors for the teachnet sources (default: the shipped weights)",
    )
    p.add_argument("--viz", action="store_true", help="show the scene live in meshcat (viz extra)")
    p.add_argument("--host", default="127.0.0.1", help=HOST_HELP)
    p.add_argument("--color-by", choices=QUANTITIES, default="stiffness", help=COLOR_HELP)
    p.add_argument("--realtime", action="store_true", help="pace to wall time and count missed deadlines")
    p.add_argument(
        "--duration",
        type=positive_float,
        default=None,
        metavar="SECONDS",
        help="episode length [s] (default: the task's duration; with --source replay, the recording's)",
    )
    p.add_argument("--seed", type=int, default=0, metavar="S", help="trial seed (demonstrator noise, bias)")
    p.add_argument(
        "--out",
        type=out_dir,
        required=True,
        metavar="DIR",
        help="folder for episode.npz and episode_gains.png (created if missing)",
    )
    p.add_argument("--no-plots", action="store_true", help="do not draw episode_gains.png")
    p.add_argument("--no-wait", action="store_true", help="with --viz, exit at the end instead of waiting")
    p.set_defaults(func=_teleop)
    r = subparsers.add_parser(
        "replay", help="replay an episode in meshcat or export a standalone HTML file (viz extra)"
    )
    r.add_argument("episode", help="an episode .npz (episode.npz of teleop, or a campaign's seed_S.npz)")
    r.add_argument(
        "--html",
        type=out_file,
        default=None,
        metavar="FILE",
        help="write a self-contained HTML file instead of serving (default: serve live)",
    )
    r.add_argument(
        "--task",
        type=task_arg,
        default=None,
        help="the scenario .yaml the episode was recorded on (default: the task named in the episode)",
    )
    r.add_argument("--color-by", choices=QUANTITIES, default="stiffness", help=COLOR_HELP)
    r.add_argument(
        "--fps", type=positive_float, default=25.0, metavar="HZ", help="animation frames per second [Hz]"
    )
    r.add_argument("--host", default="127.0.0.1", help=HOST_HELP)
    r.set_defaults(func=_replay)
