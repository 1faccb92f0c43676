"""Any robot, the same defaults: every controller reaches on two hands and two stock arms.

Acceptance of the gain rule (compliant_hand/controllers/gains.py): for the project's
Shadow hand, example-robot-data's Allegro hand (viscous damping 3-10 N m s/rad, friction
loss 5-12 N m) and its UR5 and Panda arms, with each controller's defaults, from
mid-range to random in-limit targets at most 0.3 rad away: max joint error <= 0.02 rad
within 2 s on the MuJoCo plant, torques within the effort limits, no saturation chatter.
Contacts are off in these plants: this is free-space reaching, and the random targets
would otherwise press fingers into each other.
"""

from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pytest

from compliant_hand import HandModel, assets
from compliant_hand.controllers import (
    CONTROLLERS,
    DEFAULT_RATE_PER_INERTIA,
    AdaptiveImpedanceController,
    GainLimitWarning,
    gain_bounds,
    make_controller,
)
from compliant_hand.sim import HandSim

ROBOTS = assets.example_robot_data_dir() / "robots"
LOADERS = {
    "shadow": HandModel.shadow_hand,
    "allegro": HandModel.allegro_hand,
    "ur5": lambda: HandModel.from_urdf(ROBOTS / "ur_description/urdf/ur5_robot.urdf"),
    "panda": lambda: HandModel.from_urdf(ROBOTS / "panda_description/urdf/panda.urdf"),
}
STEPS = 2000  # 2 s at 1 kHz
TOL = 0.02  # [rad]
N_TARGETS = 3


@pytest.fixture(scope="module", params=sorted(LOADERS))
def robot(request):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the Allegro loader warns about balanced inertias
        hand = LOADERS[request.param]()
    sim = HandSim(hand)
    sim.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return request.param, hand, sim


def consistent_targets(hand, sim, rng):
    """Random in-limit targets <= 0.3 rad from mid-range that respect the plant's joint equalities."""
    mid = 0.5 * (hand.lower + hand.upper)
    out = []
    names = list(hand.joint_names)
    for _ in range(N_TARGETS):
        q = np.clip(mid + rng.uniform(-0.3, 0.3, hand.nv), hand.lower, hand.upper)
        for k in range(sim.model.neq):  # e.g. the Panda's mimic finger: q1 = c0 + c1 q2
            if sim.model.eq_type[k] == mujoco.mjtEq.mjEQ_JOINT:
                j1 = names.index(sim.model.joint(int(sim.model.eq_obj1id[k])).name)
                j2 = names.index(sim.model.joint(int(sim.model.eq_obj2id[k])).name)
                c = sim.model.eq_data[k]
                q[j1] = c[0] + c[1] * q[j2]
        out.append(q)
    return mid, out


def reach(hand, sim, ctrl, q0, target):
    state = sim.reset(q0)
    ctrl.reset(state.q)
    rises = np.zeros(hand.nv, dtype=int)
    prev = np.zeros(hand.nv, dtype=bool)
    late = 0
    worst_torque = 0.0
    for k in range(STEPS):
        out = ctrl.compute(state.q, state.v, target, sim.timestep)
        assert np.isfinite(out.tau).all()
        worst_torque = max(worst_torque, float(np.max(np.abs(out.tau) / hand.effort_limit)))
        rises += out.saturated & ~prev
        prev = out.saturated
        late += int(k >= STEPS - 500 and out.saturated.any())
        state = sim.step(out.tau)
    return float(np.abs(state.q - target).max()), int(rises.max()), late, worst_torque


@pytest.mark.parametrize("controller", sorted(CONTROLLERS))
def test_defaults_reach_within_two_seconds(robot, controller):
    name, hand, sim = robot
    mid, targets = consistent_targets(hand, sim, np.random.default_rng(7))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GainLimitWarning)  # checked in the next test
        ctrl = make_controller(controller, hand)
    for target in targets:
        err, rises, late, torque = reach(hand, sim, ctrl, mid, target)
        print(
            f"{name} {controller}: max |e| = {err:.2e} rad, saturation onsets {rises}, |tau|/E {torque:.2f}"
        )
        assert err <= TOL
        assert torque <= 1.0 + 1e-12
        assert rises <= 3, "saturation chatter"  # at most a few onsets per joint (the step response)
        assert late == 0  # none in the last 0.5 s
        assert ctrl.counters()["sensor_frozen"] == ctrl.counters()["sensor_jumps"] == 0


@pytest.mark.parametrize("controller", sorted(CONTROLLERS))
def test_defaults_respect_their_own_bounds_and_warn_where_a_bound_wins(robot, controller):
    name, hand, _ = robot
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ctrl = make_controller(controller, hand)
    K, D, _ = ctrl.gains()
    bounds = gain_bounds(ctrl.joint_model(), gravity_compensated=ctrl.tau_model != "none")
    assert (K <= bounds.k_max * (1 + 1e-12)).all() and (D <= bounds.d_max * (1 + 1e-12)).all()
    assert (K > 0).all()
    cut = [str(w.message) for w in caught if issubclass(w.category, GainLimitWarning)]
    if cut:  # the warning names the joints it cut, with the values
        assert len(cut) == 1 and "->" in cut[0]
        for joint in hand.joint_names:
            if f"{joint}: " in cut[0]:
                assert joint in cut[0]
    if name == "shadow" and controller != "position":
        assert not cut  # the shipped hand's impedance defaults need no cut


def test_allegro_gains_overcome_its_damping_and_friction():
    """The issue's Allegro numbers: K from M_ii alone was ~0.04 N m/rad; the rule sees b and f."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ctrl = AdaptiveImpedanceController(HandModel.allegro_hand())
    jm = ctrl.joint_model()
    K = ctrl.theta_k[:, 0]
    assert (K > 1e3 * 0.04).all()
    assert (K * 0.02 >= 0.6 * jm.friction).all()  # pushes through >= 60 % of the friction at 0.02 rad
    w = 2 * np.pi * ctrl.bandwidth_hz
    np.testing.assert_allclose(ctrl.rate_k, DEFAULT_RATE_PER_INERTIA["k"] * K / w**2)  # scaled with K


def test_adaptive_refuses_initial_weights_outside_the_bounds_naming_them():
    hand = HandModel.from_urdf(ROBOTS / "ur_description/urdf/ur5_robot.urdf")
    with pytest.raises(
        ValueError, match=r"shoulder_pan_joint: stiffness0 in \[5000, 5000\].*bound \[0, 3000\]"
    ):
        AdaptiveImpedanceController(hand, stiffness0=5000.0)
    with pytest.warns(
        GainLimitWarning, match=r"shoulder_pan_joint: K_s [\d.]+ -> 100 N m/rad \(the given k_max"
    ):
        ctrl = AdaptiveImpedanceController(hand, k_max=100.0)
    assert (ctrl.theta_k <= 100.0).all()


def test_a_stock_arm_from_pinocchio_gets_consistent_defaults_and_a_clear_plant_error():
    """The issue's path: pin.buildModelFromUrdf -> from_pinocchio -> the default controller -> HandSim."""
    import pinocchio as pin

    from compliant_hand.exceptions import ModelLoadError

    hand = HandModel.from_pinocchio(
        pin.buildModelFromUrdf(str(ROBOTS / "ur_description/urdf/ur5_robot.urdf"))
    )
    with pytest.warns(
        GainLimitWarning, match=r"shoulder_pan_joint: K_s 4320 -> 3000 N m/rad \(effort bound\)"
    ):
        ctrl = AdaptiveImpedanceController(hand)  # was refused: K_s = 4320 > bound 3000
    assert (ctrl.theta_k <= ctrl.k_max[:, None]).all()
    with pytest.raises(ModelLoadError, match=r"has none.*HandModel.from_urdf"):
        HandSim(hand)
