"""HandSim / build_hand_spec: actuation, coupling, stepping, contacts, joint-map errors."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from compliant_hand.exceptions import InvalidParameterError, InvalidStateError, JointMapError, ModelLoadError
from compliant_hand.hand_model import HandModel
from compliant_hand.sim import DEFAULT_TIMESTEP, HandSim, JointMap, build_hand_spec

PENDULUM_MJCF = Path(__file__).resolve().parent / "models" / "pendulum2.xml"
FINGERS = ("FF", "MF", "RF", "LF")


@pytest.fixture(scope="module")
def shadow_j0(shadow) -> HandSim:
    return HandSim(shadow.hand, coupling="j0")


# ---------------------------------------------------------------- plant construction
def test_default_plant(shadow):
    hand, sim, _ = shadow
    assert sim.model.nu == 24 and sim.coupling == "none"
    assert sim.timestep == DEFAULT_TIMESTEP <= 0.002
    np.testing.assert_allclose(sim.model.opt.gravity, [0, 0, -9.81])
    np.testing.assert_array_equal(sim.transmission, np.eye(24))
    for i, name in enumerate(hand.joint_names):
        act = sim.model.actuator(f"motor_{name}")
        assert sim.model.actuator_trntype[act.id] == mujoco.mjtTrn.mjTRN_JOINT
        np.testing.assert_array_equal(act.ctrlrange, [-hand.effort_limit[i], hand.effort_limit[i]])
        dof = sim.model.joint(name).dofadr[0]
        assert sim.model.dof_damping[dof] == pytest.approx(hand.damping[i])
    assert sim.model.body("rh_fftip").mass[0] == 0.0  # tip frames are massless bodies


def test_capsules_are_fused(shadow):
    model = shadow.sim.model
    names = [model.geom(i).name for i in range(model.ngeom)]
    assert not any(n.endswith(("__cyl", "__sph0", "__sph1")) for n in names)
    capsules = [n for i, n in enumerate(names) if model.geom_type[i] == mujoco.mjtGeom.mjGEOM_CAPSULE]
    assert capsules and all("__capsule" in n for n in capsules)


def test_bad_scene_parameters(shadow, pendulum):
    with pytest.raises(InvalidParameterError, match="timestep"):
        build_hand_spec(shadow.hand, timestep=0.005)
    with pytest.raises(InvalidParameterError, match="coupling"):
        build_hand_spec(shadow.hand, coupling="tendon")
    with pytest.raises(InvalidParameterError, match="coupled_pairs"):
        build_hand_spec(pendulum, coupling="j0")


def test_pendulum_plant_from_mjcf_twin_agrees(pendulum, random_states):
    sim = HandSim(pendulum, mujoco.MjModel.from_xml_path(str(PENDULUM_MJCF)))
    for q, v in random_states(pendulum, 20, seed=21):
        pendulum.update(q, v)
        sim.set_state(q, v)
        np.testing.assert_allclose(sim.mass_matrix(), pendulum.mass_matrix(), atol=1e-12, rtol=0)
        np.testing.assert_allclose(sim.bias_force(), pendulum.nonlinear_effects(), atol=1e-12, rtol=0)
        np.testing.assert_allclose(
            sim.fingertip_positions(), pendulum.fingertip_positions(), atol=1e-12, rtol=0
        )


# ---------------------------------------------------------------- joint-map errors
def test_mujoco_model_lacking_a_joint_lists_both_sides(pendulum):
    spec = mujoco.MjSpec.from_file(str(PENDULUM_MJCF))
    spec.delete(spec.actuator("motor_j2"))
    spec.joint("j2").name = "elbow"
    with pytest.raises(JointMapError) as info:
        HandSim(pendulum, spec.compile())
    message = str(info.value)
    assert "missing in MuJoCo: ['j2']" in message
    assert "Pinocchio" in message and "MuJoCo" in message
    assert "elbow" in message and "j1" in message and "differs" in message
    assert info.value.left == ["j1", "j2"] and info.value.right == ["j1", "elbow"]


def test_hand_against_another_hands_plant(shadow, allegro):
    with pytest.raises(JointMapError, match="rh_WRJ2"):
        JointMap(shadow.hand.joint_names, allegro.sim.model)


def test_prefixed_joint_map(pendulum):
    spec = mujoco.MjSpec.from_file(str(PENDULUM_MJCF))
    for joint in spec.joints:
        joint.name = "left/" + joint.name
    for act in spec.actuators:
        act.target = "left/" + act.target
    jm = JointMap(pendulum.joint_names, spec.compile(), prefix="left/")
    assert jm.mj_names == ("left/j1", "left/j2") and jm.nv == 2


# ---------------------------------------------------------------- J0 coupling
def test_j0_coupling_transmission(shadow, shadow_j0):
    hand = shadow.hand
    sim = shadow_j0
    assert sim.model.nu == 20 and sim.coupling == "j0"
    assert sim.transmission.shape == (24, 20)
    for f in FINGERS:
        col = sim.transmission[:, sim.model.actuator(f"motor_rh_{f}J0").id]
        expected = np.zeros(24)
        expected[[hand.joint_index(f"rh_{f}J1"), hand.joint_index(f"rh_{f}J2")]] = 1.0
        np.testing.assert_array_equal(col, expected)
        with pytest.raises(KeyError):
            sim.model.actuator(f"motor_rh_{f}J1")
    # a tendon command c gives equal torque c on J1 and J2
    ctrl = np.zeros(20)
    ctrl[sim.model.actuator("motor_rh_MFJ0").id] = 0.7
    tau = sim.transmission @ ctrl
    assert tau[hand.joint_index("rh_MFJ1")] == tau[hand.joint_index("rh_MFJ2")] == pytest.approx(0.7)
    assert np.count_nonzero(tau) == 2


def test_j0_coupling_applies_the_mean_torque(shadow, shadow_j0):
    hand, sim = shadow.hand, shadow_j0
    sim.reset()
    rng = np.random.default_rng(22)
    tau = rng.uniform(-0.5, 0.5, 24)
    sim.step(tau)
    applied = sim.applied_joint_torque()
    for f in FINGERS:
        j1, j2 = hand.joint_index(f"rh_{f}J1"), hand.joint_index(f"rh_{f}J2")
        assert tau[j1] != tau[j2]
        mean = 0.5 * (tau[j1] + tau[j2])
        assert applied[j1] == pytest.approx(mean, abs=1e-12)
        assert applied[j2] == pytest.approx(mean, abs=1e-12)
    coupled = {hand.joint_index(f"rh_{f}J{k}") for f in FINGERS for k in (1, 2)}
    free = [i for i in range(24) if i not in coupled]
    np.testing.assert_allclose(applied[free], tau[free], atol=1e-12)


def test_uncoupled_plant_applies_each_torque(shadow):
    sim = shadow.sim
    sim.reset()
    tau = np.random.default_rng(23).uniform(-0.5, 0.5, 24)
    sim.step(tau)
    np.testing.assert_allclose(sim.applied_joint_torque(), tau, atol=1e-12)
    sim.reset()


# ---------------------------------------------------------------- stepping
@pytest.mark.parametrize("bad", ["over", "under", "nan", "short"])
def test_step_rejects_bad_torques(shadow, bad):
    hand, sim, _ = shadow
    sim.reset()
    tau = np.zeros(24)
    i = hand.joint_index("rh_FFJ3")
    if bad == "over":
        tau[i] = 1.01 * hand.effort_limit[i]
    elif bad == "under":
        tau[i] = -1.01 * hand.effort_limit[i]
    elif bad == "nan":
        tau[i] = np.nan
    else:
        tau = tau[:-1]
    with pytest.raises(ValueError) as info:
        sim.step(tau)
    assert isinstance(info.value, InvalidStateError)
    if bad in ("over", "under"):
        assert "motor_rh_FFJ3" in str(info.value)
    else:
        assert "24" in str(info.value)
    assert sim.time == 0.0  # nothing was stepped


def test_step_accepts_torques_at_the_limit(shadow):
    hand, sim, _ = shadow
    sim.reset()
    sim.step(hand.effort_limit * np.where(np.arange(24) % 2, 1.0, -1.0) * 0.01)
    sim.step(None, nstep=3)
    assert sim.time == pytest.approx(4 * sim.timestep)
    sim.reset()


def test_reset_and_set_state_validate(shadow):
    sim = shadow.sim
    with pytest.raises(ValueError, match="24"):
        sim.set_state(np.zeros(23))
    with pytest.raises(ValueError, match="24"):
        sim.reset(np.zeros(24), np.full(24, np.nan))


def test_gravity_compensation_holds_the_hand_still():
    """τ = g(q) from Pinocchio keeps a contact-free, palm-down hand still in MuJoCo for 0.5 s."""
    hand = HandModel.shadow_hand(gravity=[0.0, -9.81, 0.0])  # palm facing down: large wrist/finger loads
    sim = HandSim(hand)
    pose = {"rh_WRJ2": -0.3, "rh_WRJ1": 0.2, "rh_LFJ5": 0.1,
            "rh_THJ5": 0.3, "rh_THJ4": 0.6, "rh_THJ2": 0.2, "rh_THJ1": 0.3}  # fmt: skip
    for f in FINGERS:
        pose.update({f"rh_{f}J3": 0.5, f"rh_{f}J2": 0.4, f"rh_{f}J1": 0.3})
    q0 = np.zeros(24)
    for name, value in pose.items():
        q0[hand.joint_index(name)] = value
    assert np.all(q0 >= hand.lower) and np.all(q0 <= hand.upper)
    state = sim.reset(q0)
    assert sim.contacts() == []
    assert np.abs(hand.update(q0).gravity()).max() > 0.1  # the test is not vacuous
    uncompensated = HandSim(hand)
    uncompensated.reset(q0)
    uncompensated.step(np.zeros(24), nstep=100)
    assert np.abs(uncompensated.state().q - q0).max() > 1e-2
    for _ in range(int(round(0.5 / sim.timestep))):
        state = sim.step(hand.update(state.q).gravity())
    assert state.t == pytest.approx(0.5)
    assert np.abs(state.q - q0).max() < 1e-3


# ---------------------------------------------------------------- contacts
def test_no_contacts_at_rest_shadow(shadow):
    sim = shadow.sim
    sim.reset(np.zeros(24))
    assert sim.contacts() == []


def test_no_contacts_at_rest_allegro(allegro):
    hand, sim, _ = allegro
    sim.reset(hand.neutral())
    assert sim.contacts() == []


def test_curled_finger_touches_the_palm(shadow):
    hand, sim, _ = shadow
    q = np.zeros(24)
    for k in (3, 2, 1):
        j = hand.joint_index(f"rh_FFJ{k}")
        q[j] = hand.upper[j]
    tau = np.zeros(24)
    tau[hand.joint_index("rh_FFJ3")] = 0.5  # press the proximal into the palm
    sim.reset(q)
    sim.step(tau, nstep=20)
    contacts = sim.contacts()
    assert contacts
    assert any({c.body1, c.body2} == {"rh_ffproximal", "rh_palm"} for c in contacts)
    for c in contacts:
        assert np.isfinite(c.force).all() and np.isfinite(c.position).all()
        assert c.normal_force > 0.0
        assert np.linalg.norm(c.normal) == pytest.approx(1.0)
        assert c.force @ c.normal == pytest.approx(c.normal_force, rel=1e-9)
    sim.reset()


# ---------------------------------------------------------------- any model: actuators by what they drive
def test_actuators_are_mapped_by_their_joint_whatever_their_names(pendulum):
    spec = mujoco.MjSpec.from_file(str(PENDULUM_MJCF))
    for k, act in enumerate(spec.actuators):
        act.name = f"servo{k}"
    spec.actuators[0].target, spec.actuators[1].target = "j2", "j1"  # and in another order
    sim = HandSim(pendulum, spec.compile())
    np.testing.assert_array_equal(sim.transmission, [[0.0, 1.0], [1.0, 0.0]])
    sim.reset()
    sim.step(np.array([0.3, -0.2]))
    np.testing.assert_allclose(sim.applied_joint_torque(), [0.3, -0.2], atol=1e-12)


def test_an_actuator_driving_something_else_is_refused(pendulum):
    spec = mujoco.MjSpec.from_file(str(PENDULUM_MJCF))
    door = spec.worldbody.add_body(name="door", pos=[1, 0, 0])
    door.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    door.add_geom(size=[0.05, 0.05, 0.05], type=mujoco.mjtGeom.mjGEOM_BOX)
    spec.add_actuator(name="door_motor", target="hinge", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    with pytest.raises(ModelLoadError, match=r"door_motor \(joint 'hinge'\)"):
        HandSim(pendulum, spec.compile())


def test_position_servos_are_refused_or_replaced_by_motors(pendulum):
    spec = mujoco.MjSpec.from_file(str(PENDULUM_MJCF))
    spec.delete(spec.actuator("motor_j2"))
    servo = spec.add_actuator(name="servo_j2", target="j2", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    servo.set_to_position(kp=50.0)
    servo.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    servo.forcerange = [-4.0, 4.0]
    model = spec.compile()
    with pytest.raises(
        ModelLoadError, match=r"servo_j2 \(gain fixed, bias affine.*replace_actuators='motor'"
    ):
        HandSim(pendulum, model)
    sim = HandSim(pendulum, model, replace_actuators="motor")
    act = sim.model.actuator("servo_j2")
    np.testing.assert_array_equal(act.ctrlrange, [-4.0, 4.0])  # from its force limit
    assert sim.model.actuator_biastype[act.id] == mujoco.mjtBias.mjBIAS_NONE
    assert model.actuator_biastype[act.id] == mujoco.mjtBias.mjBIAS_AFFINE  # the caller's model is untouched
    with pytest.raises(InvalidParameterError, match="replace_actuators"):
        HandSim(pendulum, model, replace_actuators="position")


def test_a_bare_pinocchio_model_gets_an_error_that_says_what_to_pass(pendulum):
    import pinocchio as pin

    bare = HandModel.from_pinocchio(pin.buildModelFromUrdf(str(PENDULUM_MJCF.with_suffix(".urdf"))))
    with pytest.raises(ModelLoadError, match=r"from_urdf.*from_mjcf.*from_mujoco.*HandSim\(hand, mj_model\)"):
        HandSim(bare)
    HandSim(bare, mujoco.MjModel.from_xml_path(str(PENDULUM_MJCF)))  # a compiled model is enough


def test_urdf_with_mesh_collisions_builds_a_plant_with_the_meshes():
    from compliant_hand import assets

    urdf = assets.example_robot_data_dir() / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf"
    hand = HandModel.from_urdf(urdf)  # package://example-robot-data/... resolved as Pinocchio does
    sim = HandSim(hand)
    assert sim.model.nmesh >= 6 and sim.model.nu == 6
    assert all(sim.model.body_mass[sim.model.body(n).id] >= 0 for n in ("base_link", "wrist_3_link"))


def test_a_collision_mesh_mujoco_cannot_read_is_named(tmp_path):
    from compliant_hand import assets

    meshes = assets.example_robot_data_dir() / "robots" / "ur_description" / "meshes" / "ur5" / "visual"
    text = PENDULUM_MJCF.with_suffix(".urdf").read_text()
    text = text.replace(
        "</link>",
        f'<collision><geometry><mesh filename="{meshes / "base.dae"}"/></geometry></collision></link>',
        1,
    )
    path = tmp_path / "dae.urdf"
    path.write_text(text)
    with pytest.raises(ModelLoadError, match=r"collision mesh MuJoCo cannot read \(base.dae\)"):
        HandSim(HandModel.from_urdf(path))
    missing = tmp_path / "missing.urdf"
    missing.write_text(text.replace(str(meshes / "base.dae"), "package://nowhere/base.stl"))
    with pytest.raises(ModelLoadError, match=r"package://nowhere/base.stl.*package_dirs="):
        HandSim(HandModel.from_urdf(missing))
