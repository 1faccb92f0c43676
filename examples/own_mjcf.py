"""Your own MJCF: load it, simulate it with torque motors, and reach with the adaptive controller.

    python examples/own_mjcf.py --headless --steps 2000 [--mjcf PATH]

Without ``--mjcf`` it loads the Shadow hand that ships inside the ``gymnasium-robotics``
package (MIT; envs/assets/hand/reach.xml: 24 joints, the distal joints coupled to the
middle ones by tendon constraints, 20 position servos), or, when that package is not
installed, a small two-finger MJCF this script writes itself. The steps:

1. ``HandModel.from_mjcf(path)``: MuJoCo compiles the file and Pinocchio is built from the
   compiled model (bodies, joints, inertias, armature, damping, friction loss, effort
   limits from the actuators' force ranges).
2. ``HandSim(hand, replace_actuators="motor")``: the same file as the plant, its position
   servos replaced by motors on the same joints (torque control needs motors).
3. The default adaptive controller reaches a half-closed pose. Joints no actuator drives
   (the coupled distal joints) follow their tendon; the error is reported over the
   actuated joints.
"""

import argparse
import contextlib
import io
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np

from compliant_hand import HandModel
from compliant_hand.controllers import AdaptiveImpedanceController, GainLimitWarning
from compliant_hand.sim import HandSim

SMALL_MJCF = """<mujoco model="two_fingers">
  <compiler angle="radian"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <default>
    <joint damping="0.05" armature="1e-4" range="0 1.5"/>
    <geom type="capsule" size="0.008" mass="0.02"/>
    <position kp="2" forcerange="-0.5 0.5"/>
  </default>
  <worldbody>
    <body name="palm" pos="0 0 0.1">
      <geom type="box" size="0.03 0.01 0.03" mass="0.2"/>
      <body name="index_proximal" pos="0.015 0 0.03">
        <joint name="index_j1" axis="1 0 0"/>
        <geom fromto="0 0 0 0 0 0.04"/>
        <body name="index_distal" pos="0 0 0.04">
          <joint name="index_j2" axis="1 0 0"/>
          <geom fromto="0 0 0 0 0 0.03"/>
          <site name="index_tip" pos="0 0 0.03"/>
        </body>
      </body>
      <body name="thumb_proximal" pos="-0.015 0 0.03">
        <joint name="thumb_j1" axis="-1 0 0"/>
        <geom fromto="0 0 0 0 0 0.035"/>
        <site name="thumb_tip" pos="0 0 0.035"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position joint="index_j1"/>
    <position joint="index_j2"/>
    <position joint="thumb_j1"/>
  </actuator>
</mujoco>
"""


def gymnasium_shadow() -> Path | None:
    """envs/assets/hand/reach.xml of gymnasium-robotics, if it is installed."""
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):  # it prints a notice
            warnings.simplefilter("ignore")
            import gymnasium_robotics
    except ImportError:
        return None
    path = Path(os.path.dirname(gymnasium_robotics.__file__)) / "envs" / "assets" / "hand" / "reach.xml"
    return path if path.is_file() else None


def target_pose(hand: HandModel) -> np.ndarray:
    """Half-closed: flexion joints at 0.6 rad (distal joints as their tendon couples them), thumb opposed."""
    q = np.clip(np.zeros(hand.nv), hand.lower, hand.upper)
    for i, name in enumerate(hand.joint_names):
        short = name.split(":")[-1]
        if short[:2] in ("FF", "MF", "RF", "LF") and short[-1] in "12":
            q[i] = 0.6
        elif short in ("THJ4", "THJ3"):
            q[i] = 0.4
        elif short.endswith(("_j1", "_j2")):
            q[i] = 0.6
    # the gymnasium hand's T_*J1c tendons hold 0.00705 J0 = 0.00805 J1 (within ±0.001 m)
    for i, name in enumerate(hand.joint_names):
        if name.split(":")[-1][:2] in ("FF", "MF", "RF", "LF") and name.endswith("J0"):
            q[i] = q[hand.joint_index(name[:-1] + "1")] * 0.00805 / 0.00705
    return np.clip(q, hand.lower, hand.upper)


def main(argv=None) -> float:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--headless", action="store_true", help="no viewer (the default; kept for symmetry)")
    parser.add_argument("--steps", type=int, default=2000, help="control steps at 1 kHz")
    parser.add_argument("--mjcf", type=Path, default=None, help="your MJCF file (default: see above)")
    args = parser.parse_args(argv)

    path = args.mjcf or gymnasium_shadow()
    tmp = None
    if path is None:
        tmp = tempfile.TemporaryDirectory()
        path = Path(tmp.name) / "two_fingers.xml"
        path.write_text(SMALL_MJCF)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        hand = HandModel.from_mjcf(path)  # unactuated joints: a warning names them
        if any(":Tch_" in t for t in hand.tip_frames):  # gymnasium: a touch site beside each tip site
            hand = HandModel.from_mjcf(path, tip_frames=[t for t in hand.tip_frames if ":Tch_" not in t])
        sim = HandSim(hand, replace_actuators="motor")  # torque motors on the same joints, 1 kHz
        ctrl = AdaptiveImpedanceController(hand)
    for w in caught:
        if not issubclass(w.category, GainLimitWarning) and "no effort limit" not in str(w.message):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    q_target = target_pose(hand)
    state = sim.reset(np.clip(np.zeros(hand.nv), hand.lower, hand.upper))
    ctrl.reset(state.q)
    for _ in range(args.steps):
        state = sim.step(ctrl.compute(state.q, state.v, q_target, sim.timestep).tau)
    err = np.abs(state.q - q_target)
    actuated = sim.actuated
    worst = float(err[actuated].max())
    coupled = float(err[~actuated].max()) if (~actuated).any() else 0.0
    print(f"{path.name}: {hand.nv} joints, {sim.model.nu} motors, fingertips {list(hand.tip_frames)}")
    print(
        f"t={state.t:.3f} s  max |q - q_target| = {worst:.4f} rad over the {int(actuated.sum())} "
        f"actuated joints (tendon-coupled joints: {coupled:.4f} rad), "
        f"saturated steps {ctrl.counters()['saturated_steps']}"
    )
    if tmp is not None:
        tmp.cleanup()
    return worst


if __name__ == "__main__":
    main()
