"""Fault hooks on hand-computed cases, model-mismatch helpers, and a short campaign."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from compliant_hand.controllers import TargetFilter
from compliant_hand.exceptions import InvalidParameterError, UnknownNameError
from compliant_hand.faults import (
    FAULTS,
    DeadJoint,
    DroppedFrames,
    FrozenJoint,
    Jitter,
    Latency,
    NonFiniteFrames,
    Quantisation,
    SensorNoise,
    TargetJumps,
    TorqueSaturation,
    get_fault,
    inertia_scales,
    no_armature_hand,
    scaled_inertia_hand,
    unmodelled_friction,
)

DT = 0.001


def _stream(hook, n=3000, nv=4, f=lambda t: np.full(4, t)):
    """Feed the ramp target q_des(t) = t (every joint) through a target hook."""
    hook.reset(7)
    ts = np.arange(n) * DT
    return ts, np.array([hook.target(t, f(t)) for t in ts])


# ---------------------------------------------------------------------- target faults
def test_dropped_frames_hold_repeats_last_target_inside_bursts():
    hook = DroppedFrames(0.1, 1.0, mean_gap=0.5, mode="hold", start=0.2)
    ts, out = _stream(hook)
    bursts = hook.bursts_until(ts[-1])
    assert bursts, "no burst in 3 s"
    for a, b in bursts:
        assert 0.1 <= b - a <= 1.0 and a >= 0.2
    inside = np.array([any(a <= t < b for a, b in bursts) for t in ts])
    np.testing.assert_array_equal(out[~inside], np.repeat(ts[~inside, None], 4, axis=1))
    for a, b in bursts:  # the value held is the last target before the burst
        sel = (ts >= a) & (ts < b)
        last_before = ts[ts < a][-1]
        np.testing.assert_allclose(out[sel], last_before)
    assert np.isfinite(out).all()


def test_dropped_frames_nan_mode_and_target_filter_holds():
    hook = DroppedFrames(0.1, 1.0, mean_gap=0.5, mode="nan")
    ts, out = _stream(hook)
    bursts = hook.bursts_until(ts[-1])
    inside = np.array([any(a <= t < b for a, b in bursts) for t in ts])
    assert np.isnan(out[inside]).all() and np.isfinite(out[~inside]).all()
    flt = TargetFilter(4, stale_after=None)
    flt.reset(np.zeros(4))
    filtered = np.array([flt.filter(q, DT) for q in out])
    assert np.isfinite(filtered).all()
    a, b = bursts[0]
    sel = (ts >= a) & (ts < b)
    np.testing.assert_allclose(filtered[sel], ts[ts < a][-1])  # held the last valid target
    assert flt.counters()["nonfinite"] == 4 * int(inside.sum())


def test_dropped_frames_same_seed_same_bursts():
    a, b = DroppedFrames(), DroppedFrames()
    a.reset(3)
    b.reset(3)
    assert a.bursts_until(10.0) == b.bursts_until(10.0)
    b.reset(4)
    assert a.bursts_until(10.0) != b.bursts_until(10.0)
    with pytest.raises(InvalidParameterError, match="mode"):
        DroppedFrames(mode="zero")


@pytest.mark.parametrize("value", ["nan", "inf", "mixed"])
def test_nonfinite_frames_corrupt_whole_frames(value):
    hook = NonFiniteFrames(prob=0.3, value=value, joints="all", rate_hz=30.0)
    ts, out = _stream(hook)
    frames = np.floor(ts * 30 + 1e-9).astype(int)
    bad = ~np.isfinite(out).all(axis=1)
    assert 0.1 < bad.mean() < 0.5
    for fr in np.unique(frames):  # a frame is corrupted entirely or not at all
        sel = frames == fr
        assert bad[sel].all() or not bad[sel].any()
    if value == "nan":
        assert np.isnan(out[bad]).all()
    if value == "inf":
        assert np.isinf(out[bad]).all()
    np.testing.assert_array_equal(out[~bad], np.repeat(ts[~bad, None], 4, axis=1))


def test_nonfinite_frames_some_joints():
    hook = NonFiniteFrames(prob=1.0, value="inf", joints="some")
    _, out = _stream(hook, n=500, nv=4)
    n_bad = (~np.isfinite(out)).sum(axis=1)
    assert n_bad.min() >= 0 and n_bad.max() <= 4 and 0 < n_bad.mean() < 4


def test_target_jumps_bounded_and_one_frame_long():
    hook = TargetJumps(max_jump=1.0, rate=2.0, duration=1 / 30, n_joints=2)
    ts, out = _stream(hook, n=5000, f=lambda t: np.zeros(4))
    jumped = np.abs(out).max(axis=1) > 0
    assert jumped.any()
    assert np.abs(out).max() <= 1.0
    assert ((out != 0).sum(axis=1) <= 2).all()
    # runs of consecutive jumped steps last one frame (≈ 34 steps at 1 kHz)
    edges = np.flatnonzero(np.diff(np.r_[0, jumped.astype(int), 0]))
    lengths = edges[1::2] - edges[::2]
    assert (lengths <= math.ceil(1 / 30 / DT) + 1).all()


def test_latency_delays_by_exactly_delay():
    hook = Latency(0.1)
    ts, out = _stream(hook)
    expected = np.maximum(np.round((ts - 0.1) / DT) * DT, 0.0)
    np.testing.assert_allclose(out[:, 0], expected, atol=1e-12)


def test_jitter_delay_within_bound_and_per_frame():
    hook = Jitter(0.05, rate_hz=30.0)
    ts, out = _stream(hook)
    lag = ts - out[:, 0]
    assert lag.min() >= -1e-12 and lag.max() <= 0.05 + DT
    assert lag[ts > 0.1].std() > 0.005  # it does vary


# ---------------------------------------------------------------------- sensing faults
def test_sensor_noise_statistics():
    hook = SensorNoise(q_std=0.01, v_std=0.2)
    hook.reset(1)
    q, v = np.zeros(4), np.ones(4)
    samples = [hook.sense(0.0, q, v) for _ in range(4000)]
    dq = np.array([s[0] for s in samples])
    dv = np.array([s[1] for s in samples]) - 1
    assert abs(dq.std() - 0.01) < 0.001 and abs(dv.std() - 0.2) < 0.02
    assert abs(dq.mean()) < 0.001


def test_quantisation_rounds_to_the_resolution():
    hook = Quantisation(resolution=0.1, v_resolution=0.5)
    q, v = hook.sense(0.0, np.array([0.04, 0.06, -0.26, 1.0]), np.array([0.2, 0.3, -0.8, 0.0]))
    np.testing.assert_allclose(q, [0.0, 0.1, -0.3, 1.0])
    np.testing.assert_allclose(v, [0.0, 0.5, -1.0, 0.0])
    q, v = Quantisation(2 * math.pi / 4096).sense(0.0, np.array([0.0012]), np.array([0.7]))
    assert q[0] == pytest.approx(2 * math.pi / 4096) and v[0] == 0.7  # v untouched by default


def test_frozen_joint_sticks_from_t_start():
    hook = FrozenJoint(index=1, t_start=0.5)
    hook.reset(0)
    q, v = hook.sense(0.4, np.array([0.0, 0.4, 0.0]), np.ones(3))
    assert q[1] == 0.4 and v[1] == 1.0
    q, v = hook.sense(0.5, np.array([0.0, 0.5, 0.0]), np.ones(3))
    assert q[1] == 0.5 and v[1] == 0.0
    q, v = hook.sense(0.9, np.array([0.3, 0.9, 0.3]), np.ones(3))
    np.testing.assert_allclose(q, [0.3, 0.5, 0.3])
    np.testing.assert_allclose(v, [1.0, 0.0, 1.0])


# ---------------------------------------------------------------------- actuation faults
def test_torque_saturation_and_dead_joint():
    sat = TorqueSaturation(np.array([2.0, 2.0, 10.0]), fraction=0.5)
    np.testing.assert_allclose(sat.actuate(0.0, np.array([1.5, -0.5, -7.0])), [1.0, -0.5, -5.0])
    dead = DeadJoint(2)
    tau = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(dead.actuate(0.0, tau), [1.0, 2.0, 0.0])
    assert tau[2] == 3.0  # the caller's array is untouched
    assert sat.params() == {"name": "torque_saturation", "fraction": 0.5}


# ---------------------------------------------------------------------- model mismatch
def test_scaled_inertia_hand_scales_every_link_by_one_plus_minus_scale(shadow):
    hand = shadow.hand
    wrong = scaled_inertia_hand(hand, 0.2, seed=5)
    factors = inertia_scales(hand, 0.2, seed=5)
    assert set(np.round(factors[1:], 12)) <= {0.8, 1.2} and len(set(np.round(factors[1:], 12))) == 2
    for i in range(1, hand.model.njoints):
        a, b = hand.model.inertias[i], wrong.model.inertias[i]
        assert b.mass == pytest.approx(a.mass * factors[i])
        np.testing.assert_allclose(b.inertia, a.inertia * factors[i])
        np.testing.assert_allclose(b.lever, a.lever)
    assert wrong.joint_names == hand.joint_names
    np.testing.assert_allclose(wrong.armature, hand.armature)
    np.testing.assert_allclose(wrong.gravity_vector, hand.gravity_vector)
    np.testing.assert_allclose(
        scaled_inertia_hand(hand, 0.2, 5).model.inertias[3].mass, wrong.model.inertias[3].mass
    )
    q = hand.neutral()
    wrong.update(q)
    hand.update(q)
    assert not np.allclose(wrong.mass_matrix(), hand.mass_matrix())


def test_no_armature_hand_leaves_the_original(shadow):
    hand = shadow.hand
    bare = no_armature_hand(hand)
    assert (bare.armature == 0).all() and (hand.armature > 0).all()
    q = hand.neutral()
    hand.update(q)
    bare.update(q)
    np.testing.assert_allclose(hand.mass_matrix() - bare.mass_matrix(), np.diag(hand.armature), atol=1e-12)


def test_unmodelled_friction_sets_and_restores(shadow):
    sim = shadow.sim
    idx = sim.joint_map.dof_index
    before = sim.model.dof_frictionloss.copy()
    with unmodelled_friction(sim, np.full(sim.nv, 0.07)) as value:
        np.testing.assert_allclose(sim.model.dof_frictionloss[idx], 0.07)
        assert value.shape == (sim.nv,)
    np.testing.assert_array_equal(sim.model.dof_frictionloss, before)
    with pytest.raises(RuntimeError), unmodelled_friction(sim, 0.1):
        raise RuntimeError("boom")
    np.testing.assert_array_equal(sim.model.dof_frictionloss, before)
    with pytest.raises(InvalidParameterError):
        with unmodelled_friction(sim, -1.0):
            pass


def test_friction_actually_resists_in_the_plant(shadow):
    """A small constant torque moves a joint without friction and not with it."""
    sim = shadow.sim
    hand = shadow.hand
    j = hand.joint_index("rh_FFJ4")
    q0 = hand.neutral()

    def moved(friction):
        with unmodelled_friction(sim, friction):
            sim.reset(q0)
            hand.update(q0)
            hold = hand.gravity()
            t = hold.copy()
            t[j] += 0.02
            for _ in range(200):
                sim.step(np.clip(t, -hand.effort_limit, hand.effort_limit))
            return abs(sim.state().q[j] - q0[j])

    free, resisted = moved(0.0), moved(0.1)  # MuJoCo's friction loss is a soft constraint: some creep
    assert free > 0.02 and resisted < free / 3


# ---------------------------------------------------------------------- registry + campaign
def test_registry_covers_the_issue():
    kinds = {f.kind for f in FAULTS.values()}
    assert kinds == {"nominal", "target", "sensing", "actuation", "model"}
    for name in (
        "drop_hold",
        "drop_nan",
        "nan_frames",
        "jumps_1rad",
        "latency_50ms",
        "latency_200ms",
        "jitter_50ms",
        "noise",
        "quantise_12bit",
        "frozen_joint",
        "saturation_50pct",
        "dead_joint",
        "inertia_pm10",
        "inertia_pm20",
        "inertia_pm30",
        "no_armature",
        "friction",
    ):
        assert name in FAULTS
    with pytest.raises(UnknownNameError, match="drop_hold"):
        get_fault("nope")


def test_short_campaign_writes_both_files_and_is_clean(tmp_path):
    from compliant_hand.campaigns.faults import run_campaign, run_path

    faults = ["none", "nan_frames", "jumps_1rad", "inertia_pm30"]
    summary = run_campaign(["touch_mouse"], ["adaptive"], faults, 1, tmp_path, workers=1, progress=False)
    data = json.loads((tmp_path / "faults.json").read_text())
    md = (tmp_path / "faults.md").read_text()
    assert data["nonfinite_or_out_of_limit_total"] == 0 and summary["errors_total"] == 0
    assert data["all_gains_bounded"] is True
    for f in faults:
        cell = data["results"][f]["adaptive"]["touch_mouse"]
        assert cell["nonfinite_torques"] == 0 and cell["out_of_limit_torques"] == 0
        assert cell["gains_bounded"] is True and cell["trials"] == 1
        assert f"| {f} | adaptive | touch_mouse |" in md
        rec = json.loads(run_path(tmp_path, f, "touch_mouse", "adaptive", 0).read_text())
        assert rec["fault"] == f
    rec = json.loads(run_path(tmp_path, "nan_frames", "touch_mouse", "adaptive", 0).read_text())
    assert rec["hooks"][0]["name"] == "nonfinite_frames" and rec["counters"]["nonfinite"] > 0
    rec = json.loads(run_path(tmp_path, "inertia_pm30", "touch_mouse", "adaptive", 0).read_text())
    assert rec["controller_model"].endswith("_inertia_pm30")
    # resume: nothing is redone
    path = run_path(tmp_path, "none", "touch_mouse", "adaptive", 0)
    stamp = path.stat().st_mtime_ns
    run_campaign(["touch_mouse"], ["adaptive"], faults, 1, tmp_path, workers=1, progress=False)
    assert path.stat().st_mtime_ns == stamp
