"""Adaptive grasp: the seed's controller grasps the cube from the scripted demonstrator.

    python examples/adaptive_grasp.py              # with the meshcat viewer (viz extra)
    python examples/adaptive_grasp.py --headless --steps 2000

One episode of the ``grasp_cube`` task through :func:`compliant_hand.rollout.run_episode`:
the TeachNet-like scripted stream -> the adaptive impedance controller -> MuJoCo. Prints the
task metrics and, per hand link, the bodies it touched at the end.
"""

import argparse

from compliant_hand.controllers.registry import controller_config, from_config
from compliant_hand.rollout import run_episode
from compliant_hand.scenarios import make_task
from compliant_hand.targets import make_source


def contact_summary(task) -> str:
    """Which hand link touches which body right now, with the normal force [N]."""
    rows = [f"{c.body1} -> {c.body2}: {c.normal_force:.2f} N" for c in task.hand_object_contacts()]
    return "\n  ".join(rows) or "(no contact)"


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--headless", action="store_true", help="no meshcat viewer")
    parser.add_argument(
        "--steps", type=int, default=None, help="control steps at 1 kHz (default: the whole task)"
    )
    parser.add_argument("--task", default="grasp_cube", help="a registered task or a scenario YAML file")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    task = make_task(args.task)
    controller = from_config("adaptive", task.hand, controller_config("adaptive"))  # the campaign's settings
    observers = []
    if not args.headless:
        from compliant_hand.viz.viewer import HandViewer

        observers.append(HandViewer.for_task(task, serve=True))
    duration = None if args.steps is None else args.steps * task.sim.timestep
    log = run_episode(
        task, controller, make_source("scripted", task, seed=args.seed), seed=args.seed,
        observers=observers, duration=duration,
    )  # fmt: skip
    print(f"{args.task}, adaptive, seed {args.seed}: {log.meta['steps']} steps")
    for name in sorted(log.metrics):
        print(f"  {name:<22} {log.metrics[name]:.4g}")
    print("contacts at the end:\n  " + contact_summary(task))
    return log.metrics


if __name__ == "__main__":
    main()
