"""The fast paths compute the same numbers as the numpy reference (bit for bit), and fall back cleanly.

Each compiled kernel (the ``fast`` extra, numba) is run against its numpy reference over
random sequences that visit the rare branches too: non-finite and out-of-limit targets,
repeated (stale) targets, a changing dt, frozen and jumping sensor readings, saturation,
the stale ramp, inertia-normalised rates, no forgetting or bounds. Equality is exact
(``array_equal``), stronger than the 1e-12 the kernels are specified to.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from compliant_hand.controllers import (
    AdaptiveImpedanceController,
    FixedImpedanceController,
    PhaseBasis,
    PositionController,
    SensorWatchdog,
    TargetFilter,
)
from compliant_hand.exceptions import InvalidParameterError, InvalidStateError
from compliant_hand.hand_model import HandModel, jit
from compliant_hand.hand_model.validation import check_state, check_vector
from compliant_hand.sim import HandSim

numba = pytest.importorskip("numba", reason="the compiled kernels need the 'fast' extra (numba)")

CONFIGS = {
    "adaptive": (AdaptiveImpedanceController, {}),
    "adaptive_seed": (AdaptiveImpedanceController, {"preset": "seed_exact"}),
    "adaptive_ramp": (
        AdaptiveImpedanceController,
        {"inertia_normalised": True, "stale_ramp_time": 0.02, "stale_after": 0.005, "n_basis": 4},
    ),
    "adaptive_refdyn": (AdaptiveImpedanceController, {"tau_model": "reference_dynamics"}),
    "adaptive_no_watchdog": (AdaptiveImpedanceController, {"sensor_watchdog": False}),
    "adaptive_frozen_phase": (AdaptiveImpedanceController, {"freeze_phase": True, "tau_model": "none"}),
    "fixed": (FixedImpedanceController, {}),
    "fixed_friction": (FixedImpedanceController, {"tau_model": "joint_friction"}),
    "fixed_refdyn": (FixedImpedanceController, {"tau_model": "reference_dynamics"}),
    "position": (PositionController, {}),
}


def build(monkeypatch, mode, cls, hand, **kw):
    monkeypatch.setenv(jit.ENV, mode)
    kw = dict(kw)
    preset = kw.pop("preset", None)
    if preset is not None:
        return cls.seed_exact(hand, **kw)
    return cls(hand, **kw)


def sequence(hand, rng, steps):
    """Random states and targets that hit the filter's, the watchdog's and the law's branches."""
    q = hand.neutral()
    q_des = hand.random_configuration(rng)
    for k in range(steps):
        if k % 37 < 30:  # moving; else a frozen reading (the watchdog may flag it)
            q = np.clip(q + rng.normal(scale=0.01, size=hand.nv), hand.lower, hand.upper)
        if k % 53 == 7:
            q = q.copy()
            q[k % hand.nv] += 0.5  # a jump faster than the velocity limit (if it has one)
        v = rng.normal(scale=0.5, size=hand.nv)
        if k % 5 == 0:  # else the same target again (stale after a while)
            q_des = hand.random_configuration(rng) * 1.3  # some beyond the limits
        target = q_des.copy()
        if k % 11 == 3:
            target[rng.integers(hand.nv)] = [np.nan, np.inf, -np.inf][k % 3]
        dt = 0.001 if k < steps // 2 else 0.0015
        fresh = (None, None, None, True, False)[k % 5]
        yield q, v, target, dt, fresh


@pytest.mark.parametrize("name", sorted(CONFIGS))
@pytest.mark.parametrize("which", ["shadow", "pendulum"])
def test_kernel_controllers_equal_the_numpy_reference(shadow, pendulum, monkeypatch, name, which):
    cls, kw = CONFIGS[name]
    hand = shadow.hand if which == "shadow" else pendulum
    ref = build(monkeypatch, "numpy", cls, hand, **kw)
    fast = build(monkeypatch, "auto", cls, hand, **kw)
    assert ref._kernels is None and fast._kernels is not None
    for c in (ref, fast):
        c.reset(hand.neutral())
    for q, v, target, dt, fresh in sequence(hand, np.random.default_rng(hash(name) % 1000), 400):
        a = ref.compute(q, v, target, dt, fresh=fresh)
        b = fast.compute(q, v, target, dt, fresh=fresh)
        for field, x, y in zip(a._fields, a, b, strict=True):
            assert np.array_equal(x, y), field
    assert ref.counters() == fast.counters()
    if hasattr(ref, "theta"):
        assert np.array_equal(ref.theta, fast.theta) and ref.phase == fast.phase
    assert fast.counters()["saturated"] > 0  # the saturation branch ran


@pytest.mark.parametrize("name", ["adaptive", "fixed", "adaptive_refdyn", "fixed_refdyn"])
def test_fused_step_across_basis_blocks_equals_numpy_and_keeps_every_output(pendulum, monkeypatch, name):
    """Past the end of a basis block and a dt change (the compiled step asks for the next block);
    every ControlOutput handed out stays as it was while later steps run."""
    cls, kw = CONFIGS[name]
    ref = build(monkeypatch, "numpy", cls, pendulum, **kw)
    fast = build(monkeypatch, "auto", cls, pendulum, **kw)
    assert fast._fused is not None
    kept, copies = [], []
    for q, v, target, dt, fresh in sequence(pendulum, np.random.default_rng(5), 1300):
        a = ref.compute(q, v, target, dt, fresh=fresh)
        b = fast.compute(q, v, target, dt, fresh=fresh)
        for field, x, y in zip(a._fields, a, b, strict=True):
            assert np.array_equal(x, y), field
        kept.append(b)
        copies.append([np.copy(x) for x in b])
    for out, copy in zip(kept, copies, strict=True):
        assert all(np.array_equal(x, y) for x, y in zip(out, copy, strict=True))
    assert ref.counters() == fast.counters()
    if hasattr(ref, "theta"):
        assert np.array_equal(ref.theta, fast.theta) and ref.phase == fast.phase
        assert ref.basis.t == fast.basis.t and np.array_equal(ref.basis.g, fast.basis.g)


@pytest.mark.parametrize("name", ["adaptive_refdyn", "fixed_refdyn"])
def test_reference_dynamics_step_is_compiled_and_falls_back_with_v_des_or_a_des(shadow, monkeypatch, name):
    """Without v_des and a_des the reference step runs its two kernels around the RNEA passes;
    with either the model term runs in Python; both give the numpy reference's numbers."""
    cls, kw = CONFIGS[name]
    hand = shadow.hand
    ref = build(monkeypatch, "numpy", cls, hand, **kw)
    fast = build(monkeypatch, "auto", cls, hand, **kw)
    assert fast._fused == fast._reference_fused
    rng = np.random.default_rng(3)
    calls = {"n": 0}
    original = fast._reference_fused

    def counted(*args):
        calls["n"] += 1
        return original(*args)

    fast._fused = fast._ready = counted
    for k, (q, v, target, dt, fresh) in enumerate(sequence(hand, rng, 300)):
        extra = {}
        if k % 3 == 1:
            extra["a_des"] = rng.normal(size=hand.nv)
        elif k % 3 == 2:
            extra["v_des"] = 0.1 * rng.normal(size=hand.nv)
        a = ref.compute(q, v, target, dt, fresh=fresh, **extra)
        b = fast.compute(q, v, target, dt, fresh=fresh, **extra)
        for field, x, y in zip(a._fields, a, b, strict=True):
            assert np.array_equal(x, y), (k, field)
    assert calls["n"] == 100  # the steps without v_des and a_des
    assert ref.counters() == fast.counters()


def test_the_watchdog_branches_ran_in_the_comparison(shadow, monkeypatch):
    ctrl = build(monkeypatch, "auto", AdaptiveImpedanceController, shadow.hand)
    ctrl.reset(shadow.hand.neutral())
    for q, v, target, dt, fresh in sequence(shadow.hand, np.random.default_rng(1), 400):
        ctrl.compute(q, v, target, dt, fresh=fresh)
    c = ctrl.counters()
    assert c["sensor_jumps"] > 0 and c["nonfinite"] > 0 and c["clipped"] > 0 and c["rate_limited"] > 0


def test_target_filter_kernel_equals_numpy(monkeypatch):
    rng = np.random.default_rng(0)
    lower, upper = np.array([-1.0, -np.inf, 0.0]), np.array([1.0, np.inf, 2.0])
    made = {}
    for mode in ("numpy", "auto"):
        monkeypatch.setenv(jit.ENV, mode)
        made[mode] = TargetFilter(3, lower, upper, [2.0, np.inf, 0.5], stale_after=0.01)
    made["numpy"].reset(None)
    made["auto"].reset(None)  # first target without reset: the midpoint start
    raw = rng.normal(size=3)
    for k in range(500):
        if k % 4 == 0:
            raw = rng.normal(scale=2.0, size=3)
            if k % 12 == 0:
                raw[k % 3] = np.nan
        dt = (0.001, 0.002, 0.0)[k % 3]
        fresh = (None, True, None, False)[k % 4]
        a, b = made["numpy"].filter(raw, dt, fresh), made["auto"].filter(raw, dt, fresh)
        assert np.array_equal(a, b, equal_nan=True) and made["numpy"].stale == made["auto"].stale
    assert made["numpy"].counters() == made["auto"].counters()


def test_sensor_watchdog_kernel_equals_numpy(monkeypatch):
    rng = np.random.default_rng(1)
    made = {}
    for mode in ("numpy", "auto"):
        monkeypatch.setenv(jit.ENV, mode)
        made[mode] = SensorWatchdog(3, effort_limit=[1.0, 2.0, np.inf], velocity_limit=[2.0, 2.0, np.inf])
    q = np.zeros(3)
    for k in range(900):
        frozen = k % 150 < 90  # a stuck reading, pushed hard: flagged after frozen_time
        if not frozen:
            q = q + rng.normal(scale=1e-3, size=3)
        if k % 97 == 5:
            q = q + np.array([0.5, 0.0, 0.0])
        push = 0.8 if frozen else 0.3
        tau = None if k == 0 else rng.uniform(push, 1.0, size=3) * np.array([1.0, 2.0, 5.0])
        for wd in made.values():
            wd.check(q, 0.001, tau)
        a, b = made["numpy"], made["auto"]
        assert np.array_equal(a.scale, b.scale) and np.array_equal(a.flagged, b.flagged)
        assert a.active == b.active
    assert made["numpy"].counters() == made["auto"].counters()
    assert made["auto"].counters()["sensor_frozen"] > 0 and made["auto"].counters()["sensor_jumps"] > 0


@pytest.mark.parametrize("mode", ["numpy", "auto"])
def test_phase_basis_blocks_equal_single_steps(monkeypatch, mode):
    monkeypatch.setenv(jit.ENV, mode)
    blocked, single = PhaseBasis(10, 0.3), PhaseBasis(10, 0.3)
    for k in range(3000):  # crosses blocks and a dt change; the phase underflows the last centre
        dt = 0.001 if k < 1700 else 0.0025
        g = blocked.step(dt)
        assert np.array_equal(g, single._one_step(dt)) and blocked.s == single.s and blocked.t == single.t


def test_sim_step_kernel_equals_numpy(monkeypatch):
    monkeypatch.setenv(jit.ENV, "numpy")
    hand = HandModel.shadow_hand()
    ref = HandSim(hand)
    monkeypatch.setenv(jit.ENV, "auto")
    fast = HandSim(hand)
    assert ref._kernels is None and fast._fast_ctrl
    rng = np.random.default_rng(2)
    effort = hand.effort_limit
    for sim in (ref, fast):
        sim.reset(hand.neutral())
    for _ in range(200):
        tau = rng.uniform(-1, 1, size=hand.nv) * effort
        a, b = ref.step(tau), fast.step(tau)
        assert np.array_equal(a.q, b.q) and np.array_equal(a.v, b.v) and a.t == b.t
    for bad, match in ((np.full(hand.nv, np.nan), "non-finite"), (2 * effort, "ctrlrange")):
        for sim in (ref, fast):
            with pytest.raises(InvalidStateError, match=match):
                sim.step(bad)


def test_check_state_raises_what_check_vector_raises():
    good = np.zeros(3)
    cases = [[0.0, np.nan, 0.0], [np.inf, 0, 0], np.zeros(4), "abc", [[0.0]] * 3]
    for bad in cases:
        for q, v in ((bad, good), (good, bad)):
            name = "q" if q is bad else "v"
            with pytest.raises(InvalidStateError) as expected:
                check_vector(bad, 3, name)
            with pytest.raises(InvalidStateError) as got:
                check_state(q, v, 3)
            assert str(got.value) == str(expected.value)
    big = np.full(3, 1e200)  # q·v overflows: the full check passes it
    q, v = check_state(big, big, 3)
    assert np.array_equal(q, big) and q is not big


def test_hand_model_rebinds_its_views_when_data_is_replaced(pendulum):
    pendulum.update([0.1, 0.2], [0.0, 0.0])
    pendulum.data = pendulum.model.createData()
    pendulum.update([0.3, -0.2], [1.0, 0.5])
    assert np.shares_memory(pendulum.mass_matrix(copy=False), pendulum.data.M)
    assert np.shares_memory(pendulum.gravity(copy=False), pendulum.data.g)
    assert pendulum.q.flags.writeable is False and pendulum.v.flags.writeable is False


def test_kernel_switch(monkeypatch):
    monkeypatch.setenv(jit.ENV, "numpy")
    assert not jit.kernels_enabled()
    monkeypatch.setenv(jit.ENV, "fastest")
    with pytest.raises(InvalidParameterError, match=jit.ENV):
        jit.kernel_mode()
    monkeypatch.setitem(sys.modules, "numba", None)  # numba not installed
    monkeypatch.setenv(jit.ENV, "auto")
    assert not jit.kernels_enabled()
    monkeypatch.setenv(jit.ENV, "numba")
    with pytest.raises(InvalidParameterError, match="fast"):
        jit.kernels_enabled()


def test_numpy_fallback_builds_and_runs_without_kernels(monkeypatch, pendulum):
    monkeypatch.setenv(jit.ENV, "numpy")
    ctrl = AdaptiveImpedanceController(pendulum)
    assert ctrl._kernels is None and ctrl._fused is None and ctrl._fast is None
    out = ctrl.compute([0.1, 0.2], [0.0, 0.0], [0.0, 0.0], 0.001)
    assert all(math.isfinite(x) for x in out.tau)


@pytest.mark.parametrize("mode", ["numpy", "auto"])
def test_contact_readout_equals_the_contact_records(monkeypatch, mode):
    """Every step of a grasp: the per-step normal forces are mj_contactForce's, in the same order."""
    from compliant_hand.campaigns.grid import cached_task
    from compliant_hand.controllers.registry import make_controller
    from compliant_hand.rollout import run_episode
    from compliant_hand.scenarios.task import REGIONS
    from compliant_hand.sim.contact import ContactReadout

    task = cached_task("grasp_ball")
    monkeypatch.setenv(jit.ENV, mode)
    readout = ContactReadout(
        task.sim.model, task.sim.data, task._is_hand_body, task.body_region, task.is_object
    )
    seen = []

    def check(k, t):
        records = task.hand_object_contacts()
        acc, out = np.zeros((2, len(REGIONS))), np.empty(task.sim.data.ncon + 1)
        n = readout.read(acc, out)
        expected = np.zeros((2, len(REGIONS)))
        for c in records:
            expected[0 if task.is_object[c.body2_id] else 1, task.body_region[c.body1_id]] += c.normal_force
        assert n == len(records) and out[:n].tolist() == [c.normal_force for c in records]
        assert np.array_equal(acc, expected)
        seen.append(n)

        fast, ref = readout.records(), readout._records_numpy(task.sim.data.contact) if n else None
        if n:
            for x, y in zip(fast, ref, strict=True):
                assert np.array_equal(x, y)

    run_episode(task, make_controller("adaptive", task.hand), seed=0, duration=2.5, on_step=check)
    assert max(seen) >= 2  # the hand touched the ball


def test_compare_runs_the_longest_episodes_first(tmp_path, monkeypatch):
    from compliant_hand.campaigns import compare as campaign
    from compliant_hand.scenarios import load_scenario

    seen = []

    def fake_execute(fn, payload, **kw):
        seen.extend(job[:3] for job in payload)
        return []

    monkeypatch.setattr(campaign, "execute", fake_execute)
    tasks = ["touch_mouse", "grasp_ball", "open_door"]  # 5 s, 6 s, 5 s
    grid = campaign.run_trials(tasks, ["adaptive", "fixed"], 2, tmp_path, progress=False)
    durations = [load_scenario(t).duration for t, _, _ in seen]
    assert durations == sorted(durations, reverse=True) and len(seen) == len(grid) == 12
    assert [e for e in seen if e[0] == "touch_mouse"] == [e for e in grid if e[0] == "touch_mouse"]


def test_progress_bar_shows_episodes_per_second(capsys):
    from compliant_hand.executors import execute

    execute(abs, [-1, -2, -3], executor="serial", progress=True)
    bar = capsys.readouterr().err.replace("\r", "\n").splitlines()[-1]
    assert "ep/s" in bar and "3/3" in bar and "s/ep" not in bar
