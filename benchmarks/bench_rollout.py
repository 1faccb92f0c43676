"""Simulated seconds per wall second of a full ``grasp_ball`` episode, per controller, vs zero torque.

Run: ``python benchmarks/bench_rollout.py [--task grasp_ball] [--repeats N] [--profile]``.
The controllers run through :func:`compliant_hand.rollout.run_episode` (targets, controller,
plant step, contact readout, logging). The zero-torque baseline steps the same compiled task
for the same number of steps with ``tau = 0``, and also fires the scripted events and reads the
hand-object contacts (``task.hand_object_contacts()``) every step, as ``run_episode`` does, so
the ratio isolates what the controller, the target stream and the logging cost on top of the
plant. Each figure is the best of ``--repeats`` runs. Last line:
``adaptive_rtf=<float> zero_torque_rtf=<float> ratio=<float>``.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
import warnings

import numpy as np

from compliant_hand.controllers.registry import make_controller
from compliant_hand.rollout import run_episode
from compliant_hand.scenarios import make_task

CONTROLLERS = ("adaptive", "fixed", "position")


def zero_torque_episode(task) -> None:
    """The same episode length with zero torque; same events and contact readout per step."""
    sim = task.sim
    task.reset()
    zeros = np.zeros(task.hand.nv)
    dt = sim.timestep
    for k in range(int(round(task.spec.duration / dt))):
        task.apply_events(k * dt)
        sim.step(zeros)
        task.hand_object_contacts()


def _best_wall(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="grasp_ball")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--profile", action="store_true", help="cProfile one adaptive episode")
    args = parser.parse_args(argv)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        task = make_task(args.task)
    duration = task.spec.duration
    print(f"task={args.task} duration={duration:.2f}s steps={int(round(duration / task.sim.timestep))} "
          f"repeats={args.repeats}")

    rtf: dict[str, float] = {}
    for name in CONTROLLERS:
        controller = make_controller(name, task.hand)
        wall = _best_wall(lambda c=controller: run_episode(task, c, seed=args.seed), args.repeats)
        rtf[name] = duration / wall
        print(f"{name:>12}: wall={wall:.3f}s rtf={rtf[name]:.2f}")
    wall = _best_wall(lambda: zero_torque_episode(task), args.repeats)
    rtf["zero_torque"] = duration / wall
    print(f"{'zero_torque':>12}: wall={wall:.3f}s rtf={rtf['zero_torque']:.2f}")

    if args.profile:
        controller = make_controller("adaptive", task.hand)
        prof = cProfile.Profile()
        prof.runcall(run_episode, task, controller, args.seed)
        pstats.Stats(prof).sort_stats("tottime").print_stats(20)

    print(f"adaptive_rtf={rtf['adaptive']:.3f} zero_torque_rtf={rtf['zero_torque']:.3f} "
          f"ratio={rtf['adaptive'] / rtf['zero_torque']:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
