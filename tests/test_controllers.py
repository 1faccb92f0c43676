"""Controllers against independent references: fixed baseline, MuJoCo pendulum, Pinocchio."""

import json

import numpy as np
import pinocchio as pin
import pytest

from compliant_hand import HandModel
from compliant_hand.controllers import (
    CONTROLLERS,
    MODEL_TERMS,
    PRESETS,
    TAU_MODELS,
    AdaptiveImpedanceController,
    Controller,
    ControlOutput,
    FixedImpedanceController,
    GainLimitWarning,
    Gains,
    PositionController,
    controller_config,
    from_config,
    make_controller,
    register_model_term,
)
from compliant_hand.controllers.safety import per_joint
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
        rate_k=0.0,
        rate_d=0.0,
        rate_v=0.0,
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
    with pytest.warns(GainLimitWarning, match=r"j1: K_s 1\d{3} -> [\d.]+ N m/rad \(effort bound\)"):
        ctrl = PositionController(pendulum, bandwidth_hz=10.0)
    jm = ctrl.joint_model()
    w = 2 * np.pi * 10.0
    # j2 (undamped, light): K = m ω²; j1: m ω² exceeds the effort bound, which holds gravity within 0.01 rad
    assert ctrl.kp[1] == pytest.approx(jm.inertia[1] * w * w)
    assert ctrl.kp[0] == pytest.approx(max(20.0 / 0.05, jm.gravity[0] / 0.01))
    assert ctrl.kp[0] < jm.inertia[0] * w * w
    np.testing.assert_allclose(ctrl.kv, 2 * np.sqrt(jm.inertia * ctrl.kp))  # ζ = 1 at the heaviest pose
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
            q_target = q + 0.1 * rng.normal(size=hand.nv)
            v_d = rng.normal(size=hand.nv)
            a_d = rng.normal(size=hand.nv)
            ctrl.reset(q)
            out = ctrl.compute(q, v, q_target, DT, v_d, a_des=a_d)
            e, ed = q - q_target, v - v_d
            qr_dot, qr_ddot = v_d - 7.0 * e, a_d - 7.0 * ed
            M = pin.crba(model, data, q)
            M = np.triu(M) + np.triu(M, 1).T
            C = pin.computeCoriolisMatrix(model, data, q, v).copy()
            g = pin.rnea(model, data, q, np.zeros(hand.nv), np.zeros(hand.nv))
            np.testing.assert_allclose(out.tau_model, M @ qr_ddot + C @ qr_dot + g, rtol=1e-10, atol=1e-12)
            # special case q̇_r = q̇: the term is inverse dynamics, rnea(q, q̇, q̈_r)
            ctrl.reset(q)
            v_d2 = v + 7.0 * e
            out2 = ctrl.compute(q, v, q_target, DT, v_d2, a_des=a_d)
            expect = pin.rnea(model, data, q, v, a_d - 7.0 * (v - v_d2))
            np.testing.assert_allclose(out2.tau_model, expect, rtol=1e-10, atol=1e-12)


def test_gravity_term_and_torque_formula(pendulum):
    ctrl = FixedImpedanceController(
        pendulum, stiffness=[50.0, 10.0], damping=[2.0, 0.5], max_target_velocity=np.inf
    )
    q, v, q_target = np.array([0.3, 0.2]), np.array([0.1, -0.4]), np.array([0.1, 0.25])
    ctrl.reset(q)
    out = ctrl.compute(q, v, q_target, DT)
    model = pendulum.model
    g = pin.rnea(model, model.createData(), q, np.zeros(2), np.zeros(2))
    np.testing.assert_allclose(out.tau_model, g, rtol=1e-12)
    np.testing.assert_allclose(out.tau, g - [50.0, 10.0] * (q - q_target) - [2.0, 0.5] * v, rtol=1e-12)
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
        AdaptiveImpedanceController(pendulum, rate_k=-1.0)
    with pytest.raises(UnknownNameError, match="reference_dynamics"):
        FixedImpedanceController(pendulum, tau_model="full")


def test_registry_and_config(pendulum):
    assert set(CONTROLLERS) == {"adaptive", "fixed", "position"}
    with pytest.raises(UnknownNameError, match="adaptive, fixed, position"):
        make_controller("pid", pendulum)
    with pytest.raises(UnknownNameError, match=r"'stifness'; valid: .*stiffness"):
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
    with pytest.raises(UnknownNameError, match="preset"):
        make_controller("fixed", pendulum, preset="seed_exact")
    assert "seed_exact" in PRESETS and "default" in PRESETS


# ---------------------------------------------------------------------- public hooks
def test_gains_is_a_pure_read_and_advance_the_only_step(pendulum):
    opts = dict(stale_ramp_time=0.1, stale_after=0.01, sensor_watchdog=False)  # random q: jumps
    ctrl = AdaptiveImpedanceController(pendulum, **opts)
    twin = AdaptiveImpedanceController(pendulum, **opts)
    q0 = np.zeros(2)
    ctrl.reset(q0)
    twin.reset(q0)
    rng = np.random.default_rng(0)
    for k in range(60):
        q, v = rng.normal(scale=0.2, size=2), rng.normal(size=2)
        q_des = q0 if k > 20 else rng.normal(scale=0.3, size=2)  # then stale: the ramp runs
        before = (ctrl.theta, ctrl.phase, ctrl._scale)
        reads = [ctrl.gains() for _ in range(3)]
        assert (ctrl.theta == before[0]).all() and (ctrl.phase, ctrl._scale) == before[1:]
        for r in reads[1:]:
            assert isinstance(r, Gains) and all(
                np.array_equal(a, b) for a, b in zip(r, reads[0], strict=True)
            )
        out = ctrl.compute(q, v, q_des, DT)
        # the same step by hand: advance once, then read
        pendulum.update(q, v)
        q_target = twin.target_filter.filter(q_des, DT)
        e, e_dot = q - q_target, v
        twin.advance(e, e_dot, e_dot + twin.pi * e, DT, pendulum.mass_matrix())
        g = twin.gains()
        assert np.array_equal(g.stiffness, out.stiffness) and np.array_equal(g.damping, out.damping)
        assert np.array_equal(g.feedforward, out.feedforward)
    assert ctrl.target_filter.stale and ctrl._scale < 1.0


class IntegralImpedance(Controller):
    """The example of Controller's docstring, verbatim."""

    name = "integral"

    def __init__(self, hand, *, stiffness=1.0, damping=0.05, k_i=0.5, **kwargs):
        super().__init__(hand, **kwargs)
        self.k = per_joint(stiffness, self.nv, "stiffness")
        self.d = per_joint(damping, self.nv, "damping")
        self.k_i = float(k_i)
        self._reset()

    def _reset(self):
        self.integral = np.zeros(self.nv)

    def advance(self, e, e_dot, eps, dt, M):
        self.integral += self.k_i * e * dt

    def gains(self):
        return Gains(self.k, self.d, self.integral.copy())


def test_user_controller_with_the_two_hooks(pendulum):
    ctrl = IntegralImpedance(pendulum, tau_model="none", max_target_velocity=np.inf)
    ctrl.reset(np.zeros(2))
    q, target = np.array([0.1, -0.2]), np.zeros(2)
    for n in range(1, 4):
        out = ctrl.compute(q, np.zeros(2), target, DT)
        np.testing.assert_allclose(out.feedforward, 0.5 * n * DT * q, rtol=1e-12)
        np.testing.assert_allclose(out.tau, -1.0 * q - 0.5 * n * DT * q, rtol=1e-12)
    assert ctrl.params()["controller"] == "integral"


# ---------------------------------------------------------------------- model terms
class ViscousFriction:
    """Gravity plus viscous friction compensation, ``g(q) + b ⊙ q̇`` [N m]."""

    name = "viscous"

    def __call__(self, hand, M, e, e_dot, v_des, a_des, pi):
        return hand.gravity() + hand.damping * hand.v


def test_user_model_term_by_name_and_by_object(shadow):
    damping = np.array(shadow.damping)
    assert (damping > 0).any()
    rng = np.random.default_rng(2)
    q, v = shadow.random_configuration(rng), rng.normal(size=shadow.nv)
    q_target = np.clip(q + 0.05 * rng.normal(size=shadow.nv), shadow.lower, shadow.upper)
    K, D = np.full(shadow.nv, 0.4), np.full(shadow.nv, 0.02)
    g = pin.rnea(shadow.model, shadow.model.createData(), q, np.zeros(shadow.nv), np.zeros(shadow.nv))
    by_hand = g + damping * v
    register_model_term("viscous", ViscousFriction())
    try:
        assert "viscous" in TAU_MODELS
        for term in ("viscous", ViscousFriction()):
            ctrl = FixedImpedanceController(
                shadow, tau_model=term, stiffness=K, damping=D, max_target_velocity=np.inf
            )
            assert ctrl.tau_model == "viscous" and ctrl.params()["tau_model"] == "viscous"
            ctrl.reset(q)
            out = ctrl.compute(q, v, q_target, DT)
            np.testing.assert_allclose(out.tau_model, by_hand, rtol=1e-12, atol=1e-14)
            expect = np.clip(by_hand - K * (q - q_target) - D * v, -shadow.effort_limit, shadow.effort_limit)
            np.testing.assert_allclose(out.tau, expect, rtol=1e-12, atol=1e-14)
        with pytest.raises(InvalidParameterError, match="already registered"):
            register_model_term("viscous", ViscousFriction())
        with pytest.raises(InvalidParameterError, match="callable"):
            register_model_term("bad", 3.0)
    finally:
        MODEL_TERMS.pop("viscous", None)
    assert "viscous" not in TAU_MODELS


def test_builtin_terms_are_registered():
    assert list(TAU_MODELS)[:3] == ["none", "gravity", "reference_dynamics"]
    assert set(TAU_MODELS) == set(MODEL_TERMS)


def test_bad_model_term_output_raises(pendulum):
    ctrl = FixedImpedanceController(pendulum, tau_model=lambda *a: np.zeros(3))
    with pytest.raises(InvalidStateError, match="shape"):
        ctrl.compute(np.zeros(2), np.zeros(2), np.zeros(2), DT)


# ---------------------------------------------------------------------- model_updated
@pytest.mark.parametrize("tau_model", ["gravity", "reference_dynamics"])
def test_model_updated_equals_normal_path_and_checks_the_state(shadow, tau_model):
    a = AdaptiveImpedanceController(shadow, tau_model=tau_model, inertia_normalised=True)
    b = AdaptiveImpedanceController(shadow, tau_model=tau_model, inertia_normalised=True)
    rng = np.random.default_rng(4)
    q0 = shadow.neutral()
    a.reset(q0)
    b.reset(q0)
    for k in range(20):
        q, v = shadow.random_configuration(rng), rng.normal(size=shadow.nv)
        q_des = shadow.random_configuration(rng)
        out_a = a.compute(q, v, q_des, DT)
        shadow.update(q, v)
        arg_q = q if k % 2 else list(q)  # the same array or equal values
        out_b = b.compute(arg_q, v.copy(), q_des, DT, model_updated=True)
        for x, y in zip(out_a, out_b, strict=True):
            assert np.array_equal(x, y)
    shadow.update(q, v)
    for bad_q, bad_v in ((q + 1e-9, v), (q, 2 * v), (q[:-1], v), ([np.nan] * shadow.nv, v)):
        with pytest.raises(InvalidStateError, match="model_updated"):
            b.compute(bad_q, bad_v, q_des, DT, model_updated=True)
    steps = b.target_filter.counters()["steps"]
    shadow.set_armature(shadow.armature)  # invalidates the dynamics until the next update
    with pytest.raises(InvalidStateError, match="update"):
        b.compute(q, v, q_des, DT, model_updated=True)
    assert b.target_filter.counters()["steps"] == steps  # nothing advanced on failure
    shadow.update(q, v)


def test_controllers_sharing_one_hand_are_independent(pendulum):
    own = HandModel.from_urdf(PENDULUM, armature=0.01)
    pairs = [(make_controller(n, pendulum), make_controller(n, own)) for n in ("adaptive", "fixed")]
    rng = np.random.default_rng(1)
    for _ in range(30):
        for shared, alone in pairs:  # interleaved on the shared hand, at different states
            q, v, q_des = rng.normal(size=2), rng.normal(size=2), rng.normal(size=2)
            for x, y in zip(shared.compute(q, v, q_des, DT), alone.compute(q, v, q_des, DT), strict=True):
                assert np.array_equal(x, y)


# ---------------------------------------------------------------------- names
def test_every_unknown_name_raises_unknown_name_error(pendulum, tmp_path):
    cases = [
        (lambda: make_controller("pid", pendulum), "controller"),
        (lambda: make_controller(["adaptive"], pendulum), "controller"),
        (lambda: make_controller("fixed", pendulum, stifness=1.0), "parameter"),
        (lambda: make_controller("adaptive", pendulum, q_k=1.0), "parameter"),  # the old name
        (lambda: make_controller("adaptive", pendulum, preset="nope"), "preset"),
        (lambda: make_controller("adaptive", pendulum, preset=["seed_exact"]), "preset"),
        (lambda: from_config("adaptive", pendulum, {"tau_model": "full"}), "tau_model"),
        (lambda: FixedImpedanceController(pendulum, tau_model="full"), "tau_model"),
        (lambda: FixedImpedanceController(pendulum, tau_model=3), "tau_model"),
        (lambda: controller_config("pid"), "controller"),
        (lambda: controller_config("../controllers/fixed"), "controller"),
        (lambda: controller_config("fixed", config_dir=tmp_path), "controller"),
    ]
    for build, kind in cases:
        with pytest.raises(UnknownNameError) as info:
            build()
        assert kind in info.value.kind and info.value.valid, (kind, str(info.value))


def test_seed_exact_is_defined_once(pendulum, monkeypatch):
    seed = AdaptiveImpedanceController.seed_exact(pendulum, n_basis=4)
    assert seed.params() == make_controller("adaptive", pendulum, preset="seed_exact", n_basis=4).params()
    monkeypatch.setitem(PRESETS, "seed_exact", {**PRESETS["seed_exact"], "pi": 3.0})
    assert (AdaptiveImpedanceController.seed_exact(pendulum).pi == 3.0).all()  # the classmethod reads PRESETS


def test_task_configs_load(pendulum):
    for name in CONTROLLERS:
        config = controller_config(name)
        assert from_config(name, pendulum, config).name == name
