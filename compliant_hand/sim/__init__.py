"""MuJoCo plant: scene building, joint maps, stepping and contacts."""

from compliant_hand.sim.contact import Contact
from compliant_hand.sim.hand_sim import HandSim, HandState
from compliant_hand.sim.joint_map import JointMap
from compliant_hand.sim.scene import COUPLINGS, DEFAULT_TIMESTEP, build_hand_spec, build_scene

__all__ = [
    "COUPLINGS",
    "DEFAULT_TIMESTEP",
    "Contact",
    "HandSim",
    "HandState",
    "JointMap",
    "build_hand_spec",
    "build_scene",
]
