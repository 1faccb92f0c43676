"""TargetFilter (non-finite, limits, rate, staleness) and torque saturation."""

import numpy as np
import pytest

from compliant_hand import HandModel
from compliant_hand.controllers import (
    AdaptiveImpedanceController,
    FixedImpedanceController,
    PositionController,
    TargetFilter,
    saturate,
)
from compliant_hand.exceptions import InvalidParameterError, InvalidStateError
from compliant_hand.hand_model import jit


def make_filter(**kw):
    params = dict(
        lower=[-1.0, -1.0, 0.0], upper=[1.0, 1.0, 2.0], max_velocity=[10.0, np.inf, 1.0], stale_after=0.05
    )
    params.update(kw)
    f = TargetFilter(3, **params)
    f.reset([0.0, 0.0, 0.5])
    return f


def test_nonfinite_entries_hold_last_valid_and_are_counted():
    f = make_filter()
    out = f.filter([0.1, 0.2, 0.6], 0.1)
    np.testing.assert_allclose(out, [0.1, 0.2, 0.6])
    out = f.filter([np.nan, 0.3, np.inf], 0.1)
    np.testing.assert_allclose(out, [0.1, 0.3, 0.6])
    out = f.filter([-np.inf, np.nan, np.nan], 0.1)
    np.testing.assert_allclose(out, [0.1, 0.3, 0.6])
    assert f.counters()["nonfinite"] == 5
    assert np.isfinite(out).all()


def test_out_of_limit_targets_are_clipped_and_counted():
    f = make_filter(max_velocity=np.inf)
    out = f.filter([5.0, -3.0, 1.0], 0.01)
    np.testing.assert_array_equal(out, [1.0, -1.0, 1.0])
    assert f.counters()["clipped"] == 2


def test_rate_limit_per_joint():
    f = make_filter()
    dt = 0.01
    out = f.filter([1.0, 1.0, 2.0], dt)
    # joint 0: 10 rad/s → 0.1 per step; joint 1 unlimited; joint 2: 1 rad/s → 0.01 per step
    np.testing.assert_allclose(out, [0.1, 1.0, 0.51])
    assert f.counters()["rate_limited"] == 2
    for _ in range(20):
        out = f.filter([1.0, 1.0, 2.0], dt)
    np.testing.assert_allclose(out, [1.0, 1.0, 0.5 + 21 * 0.01])


@pytest.mark.parametrize("mode", ["numpy", "auto"])
def test_zero_dt_holds_rate_limited_joints_and_lets_unlimited_ones_follow(monkeypatch, mode):
    monkeypatch.setenv(jit.ENV, mode)  # the numpy reference and the kernel (when numba is installed)
    f = make_filter()  # max_velocity [10, inf, 1]: mixed, so the rate limit runs
    out = f.filter([1.0, 1.0, 2.0], 0.0)  # no time passed: vmax·0 = 0, but inf·0 must not be NaN
    np.testing.assert_array_equal(out, [0.0, 1.0, 0.5])
    assert f.counters()["rate_limited"] == 2
    out = f.filter([1.0, 1.0, 2.0], 0.01)  # then on at the rate limits
    np.testing.assert_allclose(out, [0.1, 1.0, 0.51])


def test_staleness_watchdog():
    f = make_filter(max_velocity=np.inf)
    f.filter([0.1, 0.1, 0.6], 0.01)
    assert not f.stale
    for _ in range(6):  # the same target again: not new
        f.filter([0.1, 0.1, 0.6], 0.01)
    assert f.stale
    c = f.counters()
    assert c["stale_events"] == 1 and c["stale_steps"] >= 1
    held = f.target
    f.filter([np.nan] * 3, 0.01)  # a NaN target is never new
    assert f.stale
    np.testing.assert_allclose(f.target, held)
    f.filter([0.2, 0.1, 0.6], 0.01)  # a new target clears it
    assert not f.stale
    for _ in range(10):
        f.filter([0.2, 0.1, 0.6], 0.01, fresh=True)  # caller says every target is new
    assert not f.stale
    f.reset([0.0, 0.0, 0.5])
    assert f.counters()["stale_events"] == 0


def test_filter_rejects_wrong_shape_and_bad_parameters():
    f = make_filter()
    with pytest.raises(InvalidStateError, match=r"shape \(3,\)"):
        f.filter([0.0, 0.0], 0.01)
    with pytest.raises(InvalidStateError):
        f.filter(["a", "b", "c"], 0.01)
    with pytest.raises(InvalidParameterError):
        TargetFilter(3, lower=[1, 1, 1], upper=[0, 0, 0])
    with pytest.raises(InvalidParameterError):
        TargetFilter(3, stale_after=-1.0)
    with pytest.raises(InvalidParameterError):
        TargetFilter(3, max_velocity=[1.0, 2.0])


def test_velocity_target_nonfinite_replaced():
    f = make_filter()
    v = f.filter_velocity([1.0, np.nan, -np.inf])
    np.testing.assert_array_equal(v, [1.0, 0.0, 0.0])
    assert f.counters()["nonfinite_velocity"] == 2
    assert f.filter_velocity(None) is None


def test_saturate():
    tau, mask = saturate(np.array([3.0, -0.5, -9.0]), np.array([2.0, 1.0, 5.0]))
    np.testing.assert_array_equal(tau, [2.0, -0.5, -5.0])
    np.testing.assert_array_equal(mask, [True, False, True])


@pytest.fixture(scope="module")
def pendulum():
    return HandModel.from_urdf("tests/models/pendulum2.urdf", armature=0.01)


@pytest.mark.parametrize("cls", [AdaptiveImpedanceController, FixedImpedanceController, PositionController])
def test_every_controller_saturates_at_effort_limit_and_counts(pendulum, cls):
    ctrl = (
        cls(pendulum, max_target_velocity=np.inf, stiffness0=1e4, bounds=False)
        if cls is AdaptiveImpedanceController
        else cls(pendulum, max_target_velocity=np.inf)
    )
    ctrl.reset(np.zeros(2))
    out = ctrl.compute(np.zeros(2), np.zeros(2), [2.5, -2.5], 0.001)
    np.testing.assert_array_equal(np.abs(out.tau), pendulum.effort_limit)
    assert out.saturated.all()
    assert (np.abs(out.tau_unsaturated) > pendulum.effort_limit).all()
    c = ctrl.counters()
    assert c["saturated"] == 2 and c["saturated_steps"] == 1
    ctrl.reset(np.zeros(2))
    assert ctrl.counters()["saturated"] == 0


def test_stale_target_ramps_adaptive_gains_down(pendulum):
    ctrl = AdaptiveImpedanceController(pendulum, stale_after=0.1, stale_ramp_time=0.2, stale_gain_floor=0.25)
    q0 = np.zeros(2)
    ctrl.reset(q0)
    k_start = ctrl.compute(q0, np.zeros(2), q0, 0.001).stiffness
    for _ in range(400):
        out = ctrl.compute(q0, np.zeros(2), q0, 0.001)
    assert ctrl.target_filter.stale
    np.testing.assert_allclose(out.stiffness, 0.25 * k_start, rtol=1e-2)
    for _ in range(300):  # new targets: back up to full stiffness
        out = ctrl.compute(q0, np.zeros(2), q0, 0.001, fresh=True)
    assert not ctrl.target_filter.stale
    assert out.stiffness[0] > 0.9 * k_start[0]
