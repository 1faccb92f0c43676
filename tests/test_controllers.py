"""Controllers against independent references: fixed baseline, MuJoCo pendulum, Pinocchio."""

import json

import numpy as np
import pinocchio as pin
import pytest

from compliant_hand import HandModel
from compliant_hand.controllers import (
    CONTROLLERS,
    PRESETS,
    AdaptiveImpedanceController,
    Controller,
    ControlOutput,
    FixedImpedanceController,
    PositionController,
    from_config,
    make_controller,
)
from compliant_hand.exceptions import InvalidParameterError, InvalidStateError, UnknownNameError
from compliant_hand.sim import HandSim

PENDULUM = "tests/models/pendulum2.urdf"
DT = 0.001


@pytest.fixture(scope="module")
def pendulum():
    return HandModel.from_urdf(PENDULUM, armature=0.01)


@pytest.fixture(scope="module")
def plant(pendulum):
    return HandSim(pendulum)


@pytest.fixture(scope="module")
def shadow():
    return HandModel.shadow_hand()


def rollout(sim, ctrl, q0, q_des, seconds):
    st = sim.reset(q0)
    ctrl.reset(q0)
    out = None
    for _ in range(int(round(seconds / DT))):
        out = ctrl.compute(st.q, st.v, q_des, DT)
        st = sim.step(out.tau)
    return st, out


# ---------------------------------------------------------------------- equivalence with baseline (b)
@pytest.mark.parametrize("tau_model", ["none", "gravity", "reference_dynamics"])
def test_adaptive_with_zero_Q_is_bit_identical_to_fixed(pendulum, plant, tau_model):
    fixed = FixedImpedanceController(
        pendulum, tau_model=tau_model, stiffness=[80.0, 15.0], damping=[4.0, 0.6]
    )
    adaptive = AdaptiveImpedanceController(
        pendulum,
        tau_model=tau_model,
        stiffness0=[80.0, 15.0],
        damping0=[4.0, 0.6],
        q_k=0.0,
        q_d=0.0,
        q_v=0.0,
        forgetting=False,
    )
    q0 = np.array([0.2, -0.1])
    st = plant.reset(q0)
    fixed.reset(q0)
    adaptive.reset(q0)
    for k in range(1000):
        q_des = np.array([0.6 * np.sin(0.004 * k), 0.3 * np.cos(0.006 * k)])
        a = fixed.compute(st.q, st.v, q_des, DT)
        b = adaptive.compute(st.q, st.v, q_des, DT)
        assert np.array_equal(a.tau, b.tau), k
        assert np.array_equal(a.stiffness, b.stiffness) and np.array_equal(a.damping, b.damping)
        assert a.cost == b.cost
        st = plant.step(a.tau)
    assert np.abs(st.q - q0).max() > 0.05  # the rollout really moved


# ---------------------------------------------------------------------- pendulum in MuJoCo
def test_feedforward_learns_gravity_without_model(pendulum, plant):
    q0 = np.array([0.5, -0.3])
    fixed = FixedImpedanceController(pendulum, tau_model="none")
    seed = AdaptiveImpedanceController.seed_exact(pendulum)
    np.testing.assert_array_equal(seed.theta_k[:, 0], fixed.stiffness)  # same initial gains
    np.testing.assert_array_equal(seed.theta_d[:, 0], fixed.damping)
    st_f, _ = rollout(plant, fixed, q0, q0, 5.0)
    st_a, out = rollout(plant, seed, q0, q0, 5.0)
    err_f = np.abs(st_f.q - q0).max()
    err_a = np.abs(st_a.q - q0).max()
    assert err_f > 1e-3  # the fixed gains sag under gravity
    assert err_a * 5 < err_f
    pendulum.update(st_a.q)
    np.testing.assert_allclose(-out.feedforward, pendulum.gravity(), rtol=0.05)  # τ = −v ≈ g(q)


@pytest.mark.parametrize("name", ["adaptive", "fixed"])
def test_gravity_model_converges(pendulum, plant, name):
    ctrl = make_controller(name, pendulum, tau_model="gravity")
    q0 = np.zeros(2)
    target = np.array([0.5, -0.3])
    st, out = rollout(plant, ctrl, q0, target, 3.0)
    assert np.abs(st.q - target).max() < 1e-3
    assert np.abs(st.v).max() < 1e-2
    assert out.cost < 1e-5


def test_position_servo_is_stiff_and_tracks(pendulum, plant):
    ctrl = PositionController(pendulum, bandwidth_hz=10.0)
    m = ctrl.kp / (2 * np.pi * 10.0) ** 2
    np.testing.assert_allclose(ctrl.kv, 2 * 2 * np.pi * 10.0 * m)  # ζ = 1
    target = np.array([0.4, 0.2])
    st, _ = rollout(plant, ctrl, np.zeros(2), target, 1.5)
    pendulum.update(st.q)
    np.testing.assert_allclose(st.q - target, -pendulum.gravity() / ctrl.kp, atol=2e-4)  # PD sag: K e = −g
    assert np.abs(st.q - target).max() < 5e-3
    with pytest.raises(InvalidParameterError, match="too high"):
        PositionController(pendulum, bandwidth_hz=200.0)


# ---------------------------------------------------------------------- model term
def test_reference_dynamics_matches_pinocchio(pendulum, shadow):
    rng = np.random.default_rng(3)
    for hand in (pendulum, shadow):
        ctrl = FixedImpedanceController(
            hand, tau_model="reference_dynamics", max_target_velocity=np.inf, clip_targets=False, pi=7.0
        )
        model = pin.Model(hand.model)
        data = model.createData()
        for _ in range(5):
            q = hand.random_configuration(rng)
            v = rng.normal(size=hand.nv)
            q_d = q + 0.1 * rng.normal(size=hand.nv)
            v_d = rng.normal(size=hand.nv)
            a_d = rng.normal(size=hand.nv)
            ctrl.reset(q)
            out = ctrl.compute(q, v, q_d, DT, v_d, a_des=a_d)
            e, ed = q - q_d, v - v_d
            qr_dot, qr_ddot = v_d - 7.0 * e, a_d - 7.0 * ed
            M = pin.crba(model, data, q)
            M = np.triu(M) + np.triu(M, 1).T
            C = pin.computeCoriolisMatrix(model, data, q, v).copy()
            g = pin.rnea(model, data, q, np.zeros(hand.nv), np.zeros(hand.nv))
            np.testing.assert_allclose(out.tau_model, M @ qr_ddot + C @ qr_dot + g, rtol=1e-10, atol=1e-12)
            # special case q̇_r = q̇: the term is inverse dynamics, rnea(q, q̇, q̈_r)
            ctrl.reset(q)
            v_d2 = v + 7.0 * e
            out2 = ctrl.compute(q, v, q_d, DT, v_d2, a_des=a_d)
            expect = pin.rnea(model, data, q, v, a_d - 7.0 * (v - v_d2))
            np.testing.assert_allclose(out2.tau_model, expect, rtol=1e-10, atol=1e-12)


def test_gravity_term_and_torque_formula(pendulum):
    ctrl = FixedImpedanceController(
        pendulum, stiffness=[50.0, 10.0], damping=[2.0, 0.5], max_target_velocity=np.inf
    )
    q, v, q_d = np.array([0.3, 0.2]), np.array([0.1, -0.4]), np.array([0.1, 0.25])
    ctrl.reset(q)
    out = ctrl.compute(q, v, q_d, DT)
    model = pendulum.model
    g = pin.rnea(model, model.createData(), q, np.zeros(2), np.zeros(2))
    np.testing.assert_allclose(out.tau_model, g, rtol=1e-12)
    np.testing.assert_allclose(out.tau, g - [50.0, 10.0] * (q - q_d) - [2.0, 0.5] * v, rtol=1e-12)
    assert isinstance(out, ControlOutput)


# ---------------------------------------------------------------------- validation, interface
@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_invalid_state_and_dt_raise(pendulum, name):
    ctrl = make_controller(name, pendulum)
    ctrl.reset(np.zeros(2))
    z = np.zeros(2)
    for bad in ([np.nan, 0.0], [0.0, np.inf]):
        with pytest.raises(InvalidStateError):
            ctrl.compute(bad, z, z, DT)
        with pytest.raises(InvalidStateError):
            ctrl.compute(z, bad, z, DT)
    with pytest.raises(InvalidStateError):
        ctrl.compute(np.zeros(3), z, z, DT)
    with pytest.raises(InvalidStateError):
        ctrl.compute(z, z, np.zeros(5), DT)
    for dt in (0.0, -1e-3, np.nan, np.inf):
        with pytest.raises(InvalidParameterError, match="dt"):
            ctrl.compute(z, z, z, dt)
    out = ctrl.compute(z, z, [np.nan, np.inf], DT)  # filtered target, finite torque
    assert np.isfinite(out.tau).all()
    assert ctrl.target_filter.counters()["nonfinite"] == 2


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_interface_name_params_json(pendulum, name):
    ctrl = make_controller(name, pendulum)
    assert isinstance(ctrl, Controller) and ctrl.name == name
    p = ctrl.params()
    assert json.loads(json.dumps(p))["controller"] == name
    out = ctrl.compute(np.zeros(2), np.zeros(2), [0.1, 0.1], DT)
    for arr in (out.tau, out.stiffness, out.damping, out.feedforward):
        assert arr.shape == (2,) and arr.dtype == np.float64
    assert isinstance(out.cost, float) and out.cost >= 0


def test_reset_restarts_phase_adaptation_and_filter(pendulum):
    ctrl = AdaptiveImpedanceController(pendulum)
    q0 = np.zeros(2)
    ctrl.reset(q0)
    theta0 = ctrl.theta
    for _ in range(50):
        ctrl.compute([0.2, 0.1], [0.5, 0.0], [1.0, 1.0], DT)
    assert ctrl.phase < 1.0 and not np.array_equal(ctrl.theta, theta0)
    assert ctrl.target_filter.counters()["steps"] == 50
    ctrl.reset(q0)
    assert ctrl.phase == 1.0
    np.testing.assert_array_equal(ctrl.theta, theta0)
    assert ctrl.target_filter.counters()["steps"] == 0
    np.testing.assert_array_equal(ctrl.target_filter.target, q0)


def test_per_joint_parameters_accept_scalar_or_array(pendulum):
    a = FixedImpedanceController(pendulum, stiffness=3.0, damping=[0.1, 0.2])
    np.testing.assert_array_equal(a.stiffness, [3.0, 3.0])
    with pytest.raises(InvalidParameterError, match=r"shape \(2,\)"):
        FixedImpedanceController(pendulum, stiffness=[1.0, 2.0, 3.0])
    with pytest.raises(InvalidParameterError):
        AdaptiveImpedanceController(pendulum, q_k=-1.0)
    with pytest.raises(UnknownNameError, match="reference_dynamics"):
        FixedImpedanceController(pendulum, tau_model="full")


def test_registry_and_config(pendulum):
    assert set(CONTROLLERS) == {"adaptive", "fixed", "position"}
    with pytest.raises(UnknownNameError, match="adaptive, fixed, position"):
        make_controller("pid", pendulum)
    with pytest.raises(InvalidParameterError, match=r"'stifness'.*allowed: .*stiffness"):
        from_config("fixed", pendulum, {"stifness": 1.0})
    ctrl = from_config("fixed", pendulum, {"stiffness": [1.0, 2.0], "tau_model": "none"})
    np.testing.assert_array_equal(ctrl.stiffness, [1.0, 2.0])
    seed = from_config("adaptive", pendulum, {"preset": "seed_exact"})
    p = seed.params()
    assert p["tau_model"] == "none" and not p["forgetting"] and not p["bounds"] and p["tau_s"] == 1.0
    assert p == AdaptiveImpedanceController.seed_exact(pendulum).params()
    default = make_controller("adaptive", pendulum, preset="default")
    assert default.params() == AdaptiveImpedanceController(pendulum).params()
    assert default.tau_model == "gravity" and default.forgetting and default.bounds
    with pytest.raises(UnknownNameError, match="seed_exact"):
        make_controller("adaptive", pendulum, preset="nope")
    with pytest.raises(InvalidParameterError, match="preset"):
        make_controller("fixed", pendulum, preset="seed_exact")
    assert "seed_exact" in PRESETS and "default" in PRESETS
