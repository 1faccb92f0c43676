"""Minimal control loop: the adaptive controller drives the MuJoCo Shadow hand to a pose.

    python examples/reach_shadow_pose.py --headless --steps 2000

Prints the final tracking error. (No viewer is opened; ``--headless`` is accepted for
symmetry with the other examples.)
"""

import argparse

import numpy as np

from compliant_hand import HandModel
from compliant_hand.controllers import AdaptiveImpedanceController
from compliant_hand.sim import HandSim


def target_pose(hand: HandModel) -> np.ndarray:
    """A collision-free half-closed hand: fingers flexed, no spread, thumb slightly opposed."""
    q = hand.neutral()
    for i, name in enumerate(hand.joint_names):
        if name[-2:] in ("J3", "J2", "J1") and not name.startswith("rh_TH"):
            q[i] = 0.8
        elif name in ("rh_THJ5", "rh_THJ4"):
            q[i] = 0.3
    return np.clip(q, hand.lower, hand.upper)


def main(argv=None) -> float:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--headless", action="store_true", help="no viewer (the default; kept for symmetry)")
    parser.add_argument("--steps", type=int, default=3000, help="control steps at 1 kHz")
    args = parser.parse_args(argv)

    hand = HandModel.shadow_hand()  # Pinocchio dynamics
    sim = HandSim(hand)  # MuJoCo plant from the same URDF, motors on every joint
    ctrl = AdaptiveImpedanceController(hand)  # shipped default preset
    q_target = target_pose(hand)

    state = sim.reset(hand.neutral())
    ctrl.reset(state.q)
    dt = sim.timestep
    for _ in range(args.steps):
        out = ctrl.compute(state.q, state.v, q_target, dt)
        state = sim.step(out.tau)

    err = np.abs(state.q - q_target)
    worst = int(np.argmax(err))
    print(
        f"t={state.t:.3f} s  max |q - q_target| = {err.max():.4f} rad ({hand.joint_names[worst]}), "
        f"mean = {err.mean():.4f} rad, J_e = {out.cost:.3e} J, "
        f"saturated steps = {ctrl.counters()['saturated_steps']}"
    )
    return float(err.max())


if __name__ == "__main__":
    main()
