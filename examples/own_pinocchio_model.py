"""Your own Pinocchio model: the adaptive controller on a finger built in code, simulated by Pinocchio.

    python examples/own_pinocchio_model.py --headless --steps 2000

A three-joint planar finger (phalanx lengths 45/25/20 mm, masses 30/15/10 g) is built
with Pinocchio's API, wrapped in a :class:`~compliant_hand.HandModel` with
``from_pinocchio`` (effort limits given explicitly), and driven to a curled pose by the
adaptive controller. The plant here is Pinocchio's own forward dynamics (ABA,
semi-implicit Euler at 1 kHz), so nothing but your model is involved.
"""

import argparse

import numpy as np
import pinocchio as pin

from compliant_hand import AdaptiveImpedanceController, HandModel

LENGTHS = (0.045, 0.025, 0.020)  # [m]
MASSES = (0.030, 0.015, 0.010)  # [kg]


def planar_finger() -> pin.Model:
    """Three revolute joints about z, each link a thin rod along x."""
    model = pin.Model()
    parent, offset = 0, 0.0
    for i, (length, mass) in enumerate(zip(LENGTHS, MASSES, strict=True)):
        placement = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        joint = model.addJoint(parent, pin.JointModelRZ(), placement, f"J{i + 1}")
        inertia = pin.Inertia.FromCylinder(mass, 0.004, length)  # axis along z: rotate to x
        rot = pin.SE3(pin.utils.rotate("y", np.pi / 2), np.array([length / 2, 0.0, 0.0]))
        model.appendBodyToJoint(joint, inertia.se3Action(rot), pin.SE3.Identity())
        parent, offset = joint, length
    tip = pin.SE3(np.eye(3), np.array([LENGTHS[-1], 0.0, 0.0]))
    model.addFrame(pin.Frame("tip", parent, tip, pin.FrameType.OP_FRAME))
    model.lowerPositionLimit[:] = 0.0
    model.upperPositionLimit[:] = 1.6
    model.velocityLimit[:] = 5.0
    model.armature[:] = 1e-5  # [kg m^2] rotor inertia
    model.gravity.linear = np.array([0.0, -9.81, 0.0])  # the finger moves in the vertical plane
    return model


def main(argv=None) -> float:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--headless", action="store_true", help="no viewer (this example opens none)")
    parser.add_argument("--steps", type=int, default=2000, help="control steps at 1 kHz")
    args = parser.parse_args(argv)

    model = planar_finger()
    model.effortLimit[:] = 0.5  # [N m]
    hand = HandModel.from_pinocchio(model, tip_frames=["tip"])
    ctrl = AdaptiveImpedanceController(hand)
    data = model.createData()
    q, v, dt = np.full(3, 0.1), np.zeros(3), 1e-3
    q_target = np.array([0.9, 0.7, 0.5])
    ctrl.reset(q)
    for _ in range(args.steps):
        out = ctrl.compute(q, v, q_target, dt)
        a = pin.aba(model, data, q, v, out.tau)  # the plant: Pinocchio's forward dynamics
        v = v + dt * a
        q = q + dt * v
    err = float(np.abs(q - q_target).max())
    tip = hand.update(q).fingertip_positions()[0]
    print(f"t={args.steps * dt:.2f} s  max |q - q_target| = {err:.4f} rad, fingertip at {np.round(tip, 4)} m")
    return err


if __name__ == "__main__":
    main()
