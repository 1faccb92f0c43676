"""Another hand, the same defaults: the three controllers reach a pose on example-robot-data's Allegro hand.

    python examples/allegro_reach.py --headless --steps 2000

The Allegro URDF gives its joints viscous damping of 3-10 N m s/rad and a friction loss
of 5-12 N m (MuJoCo applies both), against link inertias of 2e-5 to 1e-3 kg m². The
default gains are sized from that whole joint model (compliant_hand/controllers/gains.py),
so each controller reaches the pose with its defaults; gains sized from the inertia
alone stalled 0.2-0.3 rad short. The bounds that cut a default are named in a warning.
Prints each controller's final error and the worst of them.
"""

import argparse
import warnings

import numpy as np

from compliant_hand import HandModel
from compliant_hand.controllers import GainLimitWarning, make_controller
from compliant_hand.sim import HandSim


def target_pose(hand: HandModel) -> np.ndarray:
    """A collision-free curl: each finger's three flexion joints at 0.5 rad, thumb slightly opposed."""
    q = hand.neutral()
    for i, name in enumerate(hand.joint_names):
        finger, k = divmod(int(float(name.split("_")[1])), 4)
        if finger < 3 and k > 0:
            q[i] = 0.5
        elif finger == 3 and k in (0, 1):
            q[i] = 0.6
    return np.clip(q, hand.lower, hand.upper)


def main(argv=None) -> float:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--headless", action="store_true", help="no viewer (the default; kept for symmetry)")
    parser.add_argument("--steps", type=int, default=2000, help="control steps at 1 kHz")
    parser.add_argument("--quiet", action="store_true", help="hide the warnings about bounds that won")
    args = parser.parse_args(argv)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # four link inertias are balanced as MuJoCo requires
        hand = HandModel.allegro_hand()
    sim = HandSim(hand)  # MuJoCo reads the same URDF: damping and friction loss included
    q_target = target_pose(hand)
    worst = 0.0
    for name in ("adaptive", "fixed", "position"):
        with warnings.catch_warnings():
            if args.quiet:
                warnings.simplefilter("ignore", GainLimitWarning)
            ctrl = make_controller(name, hand)  # the defaults
        state = sim.reset(hand.neutral())
        ctrl.reset(state.q)
        for _ in range(args.steps):
            state = sim.step(ctrl.compute(state.q, state.v, q_target, sim.timestep).tau)
        err = np.abs(state.q - q_target)
        worst = max(worst, float(err.max()))
        print(
            f"{name:<9} max error {err.max():.4f} rad ({hand.joint_names[int(np.argmax(err))]}), "
            f"K_s {ctrl.gains().stiffness.min():.3g}..{ctrl.gains().stiffness.max():.3g} N m/rad, "
            f"saturated steps {ctrl.counters()['saturated_steps']}"
        )
    print(f"t={state.t:.3f} s  max |q - q_target| = {worst:.4f} rad (worst of the three controllers)")
    return worst


if __name__ == "__main__":
    main()
