"""HandModel.from_mujoco: Pinocchio built from MuJoCo's compiled model has MuJoCo's dynamics.

M(q) against ``mj_fullM`` and C(q, q̇) q̇ + g(q) against ``qfrc_bias`` agree within 1e-9 at
210 random states, on the project's task scenes with the Shadow hand attached, on the
gymnasium-robotics Shadow hand MJCF (24 joints, coupled by tendon constraints, 20 position
servos), and on a model that exercises every joint feature (several joints per body,
``ref`` offsets, slides, unaligned axes, sites as fingertips).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest

from compliant_hand import HandModel
from compliant_hand.exceptions import JointMapError, ModelLoadError
from compliant_hand.sim import HandSim, JointMap, build_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "tasks" / "scenes").glob("*.xml"))
N_STATES = 210
TOL = 1e-9

FEATURES_XML = """
<mujoco model="features">
  <compiler angle="radian"/>
  <option gravity="0.3 -2 -9.81"/>
  <worldbody>
    <body name="mount" pos="0.2 0 0.4" euler="0.5 0 0.2">
      <body name="a" pos="0.1 0.2 0.3" euler="0.3 0.2 0.1">
        <joint name="j1" type="hinge" axis="0.3 1 0.2" pos="0.01 0.02 0.03" ref="0.4" armature="0.01"
               damping="0.2" frictionloss="0.05" range="-1 1"/>
        <joint name="j2" type="slide" axis="1 0.5 0" ref="0.1" range="-0.2 0.3"/>
        <joint name="j3" type="hinge" axis="0 0 -1" pos="0 0.05 0" ref="-0.3"/>
        <geom type="box" size="0.05 0.02 0.01" pos="0.02 0 0" euler="0.2 0 0"/>
        <body name="b" pos="0 0 0.2" quat="0.9 0.1 0.2 0.3">
          <joint name="j4" type="hinge" axis="1 0 0" pos="0 0 -0.01"/>
          <geom type="capsule" size="0.02 0.1" pos="0 0.01 0.1"/>
          <site name="ftip" pos="0 0 0.2"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" gear="2" ctrlrange="-3 3"/>
    <position joint="j3" kp="5" forcerange="-0.7 0.7"/>
  </actuator>
</mujoco>
"""


def gym_hand_xml() -> Path:
    robotics = pytest.importorskip(
        "gymnasium_robotics", reason="gymnasium-robotics is not installed (pip install gymnasium-robotics)"
    )
    path = Path(os.path.dirname(robotics.__file__)) / "envs" / "assets" / "hand" / "reach.xml"
    if not path.is_file():
        pytest.skip(f"gymnasium-robotics ships no {path}")
    return path


def worst_difference(hand: HandModel, mj: mujoco.MjModel, seed: int = 0) -> tuple[float, float]:
    """Max |ΔM|, |Δ(C q̇ + g)| between ``hand`` and MuJoCo over N_STATES random states."""
    data = mujoco.MjData(mj)
    jm = JointMap(hand.joint_names, mj)
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(hand.lower), hand.lower, -np.pi)
    hi = np.where(np.isfinite(hand.upper), hand.upper, np.pi)
    dense = np.zeros((mj.nv, mj.nv))
    worst_m = worst_b = 0.0
    for _ in range(N_STATES):
        q, v = rng.uniform(lo, hi), rng.uniform(-3.0, 3.0, hand.nv)
        data.qpos[jm.qpos_index] = q
        data.qvel[jm.dof_index] = v
        mujoco.mj_forward(mj, data)
        mujoco.mj_fullM(mj, data, dense)
        hand.update(q, v)
        worst_m = max(worst_m, float(np.abs(jm.matrix_from_mujoco(dense) - hand.mass_matrix()).max()))
        worst_b = max(worst_b, float(np.abs(data.qfrc_bias[jm.dof_index] - hand.nonlinear_effects()).max()))
    return worst_m, worst_b


@pytest.fixture(scope="module")
def shadow():
    return HandModel.shadow_hand(gravity=[0.0, -9.81, 0.0])  # palm down, as the scenes are


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_task_scene_hand_equals_mujoco_and_the_urdf(shadow, scene):
    fixed = {"rh_WRJ2": 0.0, "rh_WRJ1": 0.0}
    mj = build_scene(shadow, scene.read_text(), fixed_joints=fixed)
    hand = HandModel.from_mujoco(mj, root="rh_forearm")
    assert set(hand.joint_names) == set(shadow.joint_names)
    assert hand.tip_frames == shadow.tip_frames
    dm, db = worst_difference(hand, mj)
    print(f"{scene.stem}: max |dM| = {dm:.1e} kg m^2, max |d bias| = {db:.1e} N m")
    assert dm <= TOL and db <= TOL
    # and equal to the URDF's Pinocchio model, joint by joint
    order = [shadow.joint_index(n) for n in hand.joint_names]
    q = shadow.random_configuration(np.random.default_rng(1))
    v = np.random.default_rng(2).uniform(-2, 2, shadow.nv)
    shadow.update(q, v)
    hand.update(q[order], v[order])
    np.testing.assert_allclose(hand.mass_matrix(), shadow.mass_matrix()[np.ix_(order, order)], atol=TOL)
    np.testing.assert_allclose(hand.nonlinear_effects(), shadow.nonlinear_effects()[order], atol=TOL)
    np.testing.assert_allclose(hand.fingertip_positions(), shadow.fingertip_positions(), atol=TOL)
    np.testing.assert_array_equal(hand.armature, shadow.armature[order])
    np.testing.assert_array_equal(hand.damping, shadow.damping[order])
    np.testing.assert_array_equal(hand.effort_limit, shadow.effort_limit[order])  # from the motors


@pytest.mark.parametrize("scene", [s for s in SCENES if "free" in s.read_text()], ids=lambda p: p.stem)
def test_scene_with_free_objects_needs_a_root(shadow, scene):
    mj = build_scene(shadow, scene.read_text())
    with pytest.raises(ModelLoadError, match=r"free-flyer and ball joints.*\(free\).*root="):
        HandModel.from_mujoco(mj)


def test_every_joint_feature():
    mj = mujoco.MjModel.from_xml_string(FEATURES_XML)
    with pytest.warns(UserWarning, match=r"no effort limit for joints \['j2', 'j4'\]"):
        hand = HandModel.from_mujoco(mj)
    assert hand.joint_names == ("j1", "j2", "j3", "j4") and hand.tip_frames == ("ftip",)
    dm, db = worst_difference(hand, mj)
    assert dm <= TOL and db <= TOL
    assert hand.armature[0] == 0.01 and hand.damping[0] == 0.2 and hand.friction[0] == 0.05
    np.testing.assert_array_equal(hand.lower[:2], [-1.0, -0.2])
    assert hand.upper[2] == np.inf  # unlimited hinge
    np.testing.assert_allclose(hand.gravity_vector, [0.3, -2.0, -9.81])
    np.testing.assert_array_equal(
        hand.effort_limit, [6.0, np.inf, 0.7, np.inf]
    )  # gear x ctrlrange; forcerange
    data = mujoco.MjData(mj)
    data.qpos[:] = [0.3, 0.05, 0.2, -0.5]
    mujoco.mj_forward(mj, data)
    hand.update(data.qpos.copy())
    np.testing.assert_allclose(hand.fingertip_positions()[0], data.site_xpos[0], atol=TOL)
    np.testing.assert_allclose(hand.frame_placement("b").translation, data.xpos[mj.body("b").id], atol=TOL)
    limited = HandModel.from_mujoco(mj, effort_limit={"j2": 5.0, "j4": 1.0})
    np.testing.assert_array_equal(limited.effort_limit, [6.0, 5.0, 0.7, 1.0])


def test_ball_joint_is_refused_by_name():
    xml = FEATURES_XML.replace(
        '<joint name="j4" type="hinge" axis="1 0 0" pos="0 0 -0.01"/>', '<joint name="j4" type="ball"/>'
    )
    with pytest.raises(ModelLoadError, match=r"j4 \(ball\)"):
        HandModel.from_mujoco(mujoco.MjModel.from_xml_string(xml))


def test_urdf_through_mujoco_equals_the_urdf_loader(pendulum):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        twin = HandModel.from_mujoco(ROOT / "tests" / "models" / "pendulum2.urdf")
    twin.set_armature(pendulum.armature)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, v = pendulum.random_configuration(rng), rng.uniform(-2, 2, 2)
        np.testing.assert_allclose(
            twin.update(q, v).mass_matrix(), pendulum.update(q, v).mass_matrix(), atol=TOL
        )
        np.testing.assert_allclose(twin.nonlinear_effects(), pendulum.nonlinear_effects(), atol=TOL)


def test_compiled_model_hand_simulates_a_copy():
    mj = mujoco.MjModel.from_xml_string(
        FEATURES_XML.replace('<position joint="j3" kp="5"', '<motor joint="j3"')
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hand = HandModel.from_mujoco(mj)
    sim = HandSim(hand)
    assert sim.model is not mj and sim.model.nu == 2
    with pytest.raises(ModelLoadError, match="compiled mujoco.MjModel"):
        build_scene(hand, None)


# ---------------------------------------------------------------- the gymnasium-robotics Shadow hand
@pytest.fixture(scope="module")
def gym_hand():
    path = gym_hand_xml()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        hand = HandModel.from_mjcf(
            path, tip_frames=[f"robot0:S_{f}tip" for f in ("ff", "mf", "rf", "lf", "th")]
        )
    return path, hand, [str(w.message) for w in caught]


def test_gym_shadow_dynamics_equal_mujoco(gym_hand):
    path, hand, _ = gym_hand
    assert hand.nv == 24
    mj = mujoco.MjModel.from_xml_path(str(path))
    dm, db = worst_difference(hand, mj)
    print(f"gymnasium-robotics Shadow: max |dM| = {dm:.1e} kg m^2, max |d bias| = {db:.1e} N m")
    assert dm <= TOL and db <= TOL


def test_gym_shadow_effort_limits_come_from_the_servos(gym_hand):
    path, hand, messages = gym_hand
    mj = mujoco.MjModel.from_xml_path(str(path))
    for a in range(mj.nu):
        joint = mj.joint(int(mj.actuator_trnid[a, 0])).name
        assert hand.effort_limit[hand.joint_index(joint)] == pytest.approx(mj.actuator_forcerange[a, 1])
    distal = [f"robot0:{f}J0" for f in ("FF", "MF", "RF", "LF")]  # coupled by tendons, no actuator
    assert all(np.isinf(hand.effort_limit[hand.joint_index(j)]) for j in distal)
    assert any("no effort limit" in m and all(j in m for j in distal) for m in messages)


def test_gym_shadow_plant_needs_motors_and_replaces_its_servos(gym_hand):
    _, hand, _ = gym_hand
    with pytest.raises(
        ModelLoadError, match=r"torque control needs motor actuators.*replace_actuators='motor'"
    ):
        HandSim(hand)
    sim = HandSim(hand, replace_actuators="motor")
    assert sim.model.nu == 20 and sim.transmission.shape == (24, 20)
    assert sim.timestep == 0.001
    assert int(sim.actuated.sum()) == 20
    for a in range(sim.model.nu):
        assert sim.model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE
        np.testing.assert_allclose(sim.model.actuator_ctrlrange[a], sim.model.actuator_forcerange[a])
    sim.reset()
    tau = np.zeros(24)
    i = hand.joint_index("robot0:FFJ2")
    tau[i] = 0.5
    sim.step(tau)
    assert sim.applied_joint_torque()[i] == pytest.approx(0.5)


def test_joint_lists_that_differ_are_printed_both_ways(gym_hand):
    path, hand, _ = gym_hand
    spec = mujoco.MjSpec.from_file(str(path))
    body = spec.body("robot0:ffdistal")
    body.add_joint(name="robot0:extra", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[1, 0, 0], range=[-1, 1])
    with pytest.raises(JointMapError, match=r"missing in the Pinocchio model: \['robot0:extra'\]") as info:
        HandSim(hand, spec.compile(), replace_actuators="motor")
    assert "robot0:FFJ0" in str(info.value) and "differs" in str(info.value)
