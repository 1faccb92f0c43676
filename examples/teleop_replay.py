"""Teleoperation replay: record a session's target stream, then drive another controller with it.

    python examples/teleop_replay.py --headless --steps 1500

First the live loop runs (``run_episode`` with a wall-clock pacer, as ``compliant-hand
teleop --realtime`` does) and its recording is saved; then the recorded ``q_des`` is
replayed through the ``replay`` target source into the fixed-gain controller, as fast as
possible. Prints the pacing statistics and how closely the replay reproduces the targets.
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np

from compliant_hand.controllers.registry import make_controller
from compliant_hand.pacing import RateLimiter
from compliant_hand.rollout import LOG_EVERY, run_episode
from compliant_hand.scenarios import make_task
from compliant_hand.targets import make_source


def main(argv=None) -> float:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--headless", action="store_true", help="no meshcat viewer")
    parser.add_argument("--steps", type=int, default=2000, help="control steps at 1 kHz")
    parser.add_argument("--task", default="turn_cap", help="a registered task or a scenario YAML file")
    args = parser.parse_args(argv)

    task = make_task(args.task)
    duration = args.steps * task.sim.timestep
    observers = []
    if not args.headless:
        from compliant_hand.viz.viewer import HandViewer

        observers.append(HandViewer.for_task(task, serve=True))
    pacer = RateLimiter(LOG_EVERY * task.sim.timestep)  # real time, one deadline per logged sample
    live = run_episode(
        task, make_controller("adaptive", task.hand), make_source("scripted", task, seed=1),
        pacer=pacer, observers=observers, duration=duration, stop_on_interrupt=True,
    )  # fmt: skip
    rate = live.meta["realtime"]
    print(f"live: {live.meta['steps']} steps, {rate['missed']} of {rate['ticks']} deadlines missed")
    with tempfile.TemporaryDirectory() as tmp:
        path = live.save(Path(tmp) / "episode.npz")
        replay = make_source("replay", task, replay_file=path)
        again = run_episode(task, make_controller("fixed", task.hand), replay, duration=duration)
    n = min(len(live.arrays["t"]), len(again.arrays["t"]))
    gap = float(np.abs(live.arrays["q_des"][:n] - again.arrays["q_des"][:n]).max())
    print(f"replay through the fixed-gain controller: max |q_des(live) - q_des(replay)| = {gap:.4f} rad")
    print(f"tracking RMS: live adaptive {live.metrics['tracking_rms']:.4f} rad, "
          f"replayed fixed {again.metrics['tracking_rms']:.4f} rad")  # fmt: skip
    return gap


if __name__ == "__main__":
    main()
