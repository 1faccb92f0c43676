"""SensorWatchdog: frozen readings under torque and impossible jumps are flagged, the joint is de-gained."""

from __future__ import annotations

import numpy as np
import pytest

from compliant_hand import HandModel
from compliant_hand.controllers import (
    AdaptiveImpedanceController,
    FixedImpedanceController,
    PositionController,
    SensorWatchdog,
)
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.faults import FrozenJoint
from compliant_hand.sim import HandSim

DT = 0.001


def watchdog(**kw) -> SensorWatchdog:
    return SensorWatchdog(2, effort_limit=[2.0, 1.0], velocity_limit=[2.0, 2.0], **kw)


def test_frozen_reading_under_large_torque_is_flagged_after_frozen_time():
    wd = watchdog(frozen_time=0.05, frozen_torque=0.5, ramp_time=0.1, gain_floor=0.2)
    q = np.array([0.3, 0.1])
    tau = np.array([1.2, 0.1])  # joint 0 at 60 % of its limit, joint 1 at 10 %
    wd.check(q, DT, None)
    for k in range(49):
        wd.check(q, DT, tau)
        assert not wd.flagged.any(), k
    wd.check(q, DT, tau)
    assert wd.flagged.tolist() == [True, False]
    assert wd.counters() == {"sensor_frozen": 1, "sensor_jumps": 0, "sensor_flagged_steps": 1}
    for _ in range(200):
        wd.check(q, DT, tau)
    assert wd.scale[0] == pytest.approx(0.2) and wd.scale[1] == 1.0  # ramped to the floor
    assert wd.counters()["sensor_frozen"] == 1  # one event, however long it lasts
    # the reading moves again: cleared, the gains ramp back over ramp_time
    for k in range(150):
        wd.check(q + np.array([1e-4 * (k + 1), 0.0]), DT, tau)
    assert not wd.flagged.any() and wd.scale[0] == 1.0 and not wd.active


def test_small_torque_noise_floor_and_moving_joints_are_not_flagged():
    wd = watchdog()
    rng = np.random.default_rng(0)
    q = np.array([0.3, 0.1])
    for _ in range(500):  # frozen but pushed gently: plausible (a joint at rest)
        wd.check(q, DT, np.array([0.5, 0.2]))
    for _ in range(500):  # pushed hard but moving by more than the floor
        q = q + rng.normal(scale=1e-6, size=2)
        wd.check(q, DT, np.array([1.5, 0.9]))
    assert not wd.flagged.any() and wd.counters()["sensor_frozen"] == 0
    floor = watchdog(noise_floor=1e-5)  # a noisy encoder: changes below the floor count as frozen
    for _ in range(100):
        q = q + rng.normal(scale=1e-7, size=2)
        floor.check(q, DT, np.array([1.5, 0.9]))
    assert floor.flagged.all()


def test_jumps_faster_than_the_velocity_limit_are_flagged_and_held():
    wd = watchdog(jump_margin=0.05, hold_time=0.2)
    q = np.zeros(2)
    wd.check(q, DT, None)
    wd.check(q + [0.04, 0.0], DT, None)  # 0.04 rad in 1 ms: within v·dt + margin
    assert not wd.flagged.any()
    wd.check(q + [0.2, 0.0], DT, None)  # a glitch of 0.16 rad
    assert wd.flagged.tolist() == [True, False] and wd.counters()["sensor_jumps"] == 1
    for _ in range(198):
        wd.check(q + [0.2, 0.0], DT, None)
    assert wd.flagged[0]
    for _ in range(3):
        wd.check(q + [0.2, 0.0], DT, None)
    assert not wd.flagged.any()


def test_bad_watchdog_parameters_are_refused(pendulum):
    with pytest.raises(InvalidParameterError, match="gain_floor"):
        watchdog(gain_floor=1.5)
    with pytest.raises(InvalidParameterError, match="frozen_time"):
        watchdog(frozen_time=0.0)
    with pytest.raises(InvalidParameterError, match="sensor_watchdog"):
        FixedImpedanceController(pendulum, sensor_watchdog={"no_such_option": 1})


@pytest.fixture(scope="module")
def shadow_pair():
    hand = HandModel.shadow_hand()
    return hand, HandSim(hand)


def _episode(hand, sim, ctrl, target, steps, hook=None):
    state = sim.reset(hand.neutral())
    ctrl.reset(state.q)
    i = hand.joint_index("rh_FFJ3")
    true_max, flagged_at = -np.inf, None
    for k in range(steps):
        q, v = state.q, state.v
        if hook is not None:
            q, v = hook.sense(k * DT, q, v)
        out = ctrl.compute(q, v, target, DT)
        if flagged_at is None and ctrl.watchdog is not None and ctrl.watchdog.flagged[i]:
            flagged_at = k
        state = sim.step(out.tau)
        true_max = max(true_max, state.q[i])
    return true_max, flagged_at, out


@pytest.mark.parametrize("cls", [AdaptiveImpedanceController, FixedImpedanceController, PositionController])
def test_frozen_ffj3_is_flagged_and_degained_in_the_plant(shadow_pair, cls):
    """The campaign's frozen_joint fault: FFJ3's reading sticks while the target asks for flexion."""
    hand, sim = shadow_pair
    i = hand.joint_index("rh_FFJ3")
    target = hand.neutral()
    target[i] = 1.2
    hook = FrozenJoint(i, t_start=0.0)
    ctrl = cls(hand)
    true_max, flagged_at, out = _episode(hand, sim, ctrl, target, 1500, hook)
    assert flagged_at is not None and flagged_at < 300  # within 0.3 s
    c = ctrl.counters()
    assert c["sensor_frozen"] == 1 and c["sensor_flagged_steps"] > 1000
    assert ctrl.watchdog.scale[i] == pytest.approx(0.2)
    assert out.stiffness[i] == pytest.approx(
        0.2 * ctrl.gains().stiffness[i], rel=1e-12
    )  # ramped to the floor
    others = [j for j in range(hand.nv) if j != i]
    np.testing.assert_array_equal(out.stiffness[others], ctrl.gains().stiffness[others])  # only FFJ3
    if cls is AdaptiveImpedanceController:
        theta = ctrl.theta[:, i].copy()
        ctrl.compute(hand.q, hand.v, target, DT)
        np.testing.assert_array_equal(ctrl.theta[:, i], theta)  # adaptation frozen for FFJ3


def test_frozen_ffj3_adaptive_stops_winding_up(shadow_pair):
    """Without the watchdog the adaptive law integrates the phantom error and saturates FFJ3."""
    hand, sim = shadow_pair
    i = hand.joint_index("rh_FFJ3")
    target = hand.neutral()
    target[i] = 1.2
    blind = AdaptiveImpedanceController(hand, sensor_watchdog=False)
    off, _, out_off = _episode(hand, sim, blind, target, 2000, FrozenJoint(i, 0.2))
    ctrl = AdaptiveImpedanceController(hand)
    on, _, out_on = _episode(hand, sim, ctrl, target, 2000, FrozenJoint(i, 0.2))
    print(
        f"FFJ3: true max {off:.3f} / {on:.3f} rad, "
        f"final torque {out_off.tau[i]:.2f} / {out_on.tau[i]:.2f} N m, "
        f"K_s {out_off.stiffness[i]:.2f} / {out_on.stiffness[i]:.2f} N m/rad (watchdog off / on)"
    )
    assert abs(out_off.tau[i]) == pytest.approx(hand.effort_limit[i])  # wound up to the limit
    assert abs(out_on.tau[i]) < 0.5 * abs(out_off.tau[i])
    assert out_on.stiffness[i] < 0.2 * out_off.stiffness[i]


def test_no_flags_in_a_nominal_reach(shadow_pair):
    hand, sim = shadow_pair
    target = hand.neutral()
    target[hand.joint_index("rh_FFJ3")] = 1.0
    for cls in (AdaptiveImpedanceController, FixedImpedanceController, PositionController):
        ctrl = cls(hand)
        _episode(hand, sim, ctrl, target, 1000)
        c = ctrl.counters()
        assert c["sensor_frozen"] == c["sensor_jumps"] == c["sensor_flagged_steps"] == 0


def test_watchdog_off_and_params(pendulum):
    ctrl = FixedImpedanceController(pendulum, sensor_watchdog=False)
    assert ctrl.watchdog is None and "sensor_frozen" not in ctrl.counters()
    assert ctrl.params()["sensor_watchdog"] is None
    ctrl = FixedImpedanceController(pendulum, sensor_watchdog={"gain_floor": 0.5})
    assert ctrl.params()["sensor_watchdog"]["gain_floor"] == 0.5
