"""Position baseline: the same grasp with the stiff position servo and the fixed-gain impedance.

    python examples/position_baseline.py --headless --steps 3000

Runs one task with each of the three controllers on the same seed (same target stream) and
prints their tracking error, contact forces and task outcome side by side: the
comparison of ``compliant-hand compare``, for one episode.
"""

import argparse

from compliant_hand.controllers.registry import controller_config, from_config
from compliant_hand.rollout import run_episode
from compliant_hand.scenarios import make_task

COLUMNS = ("success", "tracking_rms", "max_contact_force", "mean_contact_force", "peak_tau")


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--headless", action="store_true", help="no viewer (this example opens none)")
    parser.add_argument(
        "--steps", type=int, default=None, help="control steps at 1 kHz (default: the whole task)"
    )
    parser.add_argument("--task", default="grasp_cube", help="a registered task or a scenario YAML file")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    task = make_task(args.task)
    duration = None if args.steps is None else args.steps * task.sim.timestep
    results = {}
    print(f"{'controller':<10} " + " ".join(f"{c:>18}" for c in COLUMNS))
    for name in ("position", "fixed", "adaptive"):
        controller = from_config(name, task.hand, controller_config(name))
        m = run_episode(task, controller, seed=args.seed, duration=duration).metrics
        results[name] = m
        print(f"{name:<10} " + " ".join(f"{m[c]:>18.4g}" for c in COLUMNS))
    return results


if __name__ == "__main__":
    main()
