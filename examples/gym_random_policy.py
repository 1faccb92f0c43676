"""A random policy in a task's Gymnasium environment, and its success rate (gym extra).

    python examples/gym_random_policy.py --task grasp_ball --episodes 5
    python examples/gym_random_policy.py --headless --steps 400

``gymnasium.make("compliant_hand/<task>-v0")``: the agent sends joint targets at
``--action-hz`` (50 Hz: 20 control steps each); the adaptive impedance controller turns them
into torques at 1 kHz. Random targets rarely solve a task: the point is the loop, the
observation (q, v, object poses, fingertip forces), the reward (the task metric's
progress) and ``info`` (gains, torques, success). ``--steps`` caps each episode at that
many 1 kHz control steps (default: the scenario's duration).
"""

import argparse

import gymnasium as gym
import numpy as np

import compliant_hand.envs  # noqa: F401 - registers compliant_hand/<task>-v0


def main(argv=None) -> float:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--headless", action="store_true", help="accepted for uniformity (the env draws nothing)"
    )
    parser.add_argument("--steps", type=int, default=None, help="control steps at 1 kHz per episode (a cap)")
    parser.add_argument("--task", default="touch_mouse", help="a registered task")
    parser.add_argument("--controller", default="adaptive", choices=("adaptive", "fixed", "position"))
    parser.add_argument("--action", default="joints", choices=("joints", "impedance"))
    parser.add_argument("--action-hz", type=float, default=50.0)
    parser.add_argument("--episodes", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    env = gym.make(
        f"compliant_hand/{args.task}-v0",
        controller=args.controller,
        action=args.action,
        action_hz=args.action_hz,
    )
    per_step = env.unwrapped.control_steps
    cap = None if args.steps is None else max(1, args.steps // per_step)
    env.action_space.seed(args.seed)
    rng = np.random.default_rng(args.seed)
    q0 = env.unwrapped.task.q0
    successes, returns = [], []
    for episode in range(args.episodes):
        obs, info = env.reset(seed=args.seed + episode)
        total, n = 0.0, 0
        while True:
            action = env.action_space.sample()
            nv = q0.size
            # a random walk around the initial pose: uniform targets would slam the joints
            action[:nv] = q0 + 0.3 * rng.uniform(-1.0, 1.0, nv)
            obs, reward, terminated, truncated, info = env.step(action)
            total += reward
            n += 1
            if terminated or truncated or (cap is not None and n >= cap):
                break
        successes.append(bool(info["success"]))
        returns.append(total)
        print(
            f"episode {episode}: {n} steps ({n * per_step} control steps), return {total:.4g} "
            f"({env.unwrapped.task_metric_name} {info['task_metric']:.4g}), success {info['success']}, "
            f"max fingertip force {obs['contact_force'].max():.2f} N"
        )
    rate = float(np.mean(successes))
    print(
        f"random policy on compliant_hand/{args.task}-v0: "
        f"success rate {rate:.2f} over {args.episodes} episodes"
    )
    env.close()
    return rate


if __name__ == "__main__":
    main()
