"""Update laws, forgetting, projection and the phase/basis against closed forms.

The readable law lives in tests/reference_adaptation.py; the controller's in-place fast
path is checked against it over random sequences.
"""

import math

import numpy as np
import pytest
import reference_adaptation as ad

from compliant_hand import HandModel
from compliant_hand.controllers import AdaptiveImpedanceController, PhaseBasis, gaussian_basis
from compliant_hand.exceptions import InvalidParameterError

PENDULUM = "tests/models/pendulum2.urdf"


@pytest.fixture(scope="module")
def pendulum():
    return HandModel.from_urdf(PENDULUM, armature=0.01)


def test_sliding_error_and_forgetting_closed_form():
    e = np.array([0.1, -0.2])
    ed = np.array([0.5, 0.3])
    eps = ad.sliding_error(e, ed, 4.0)
    np.testing.assert_array_equal(eps, [0.5 + 0.4, 0.3 - 0.8])
    assert ad.forgetting_factor(eps, 0.3, 2.0) == pytest.approx(0.3 / (1 + 2.0 * (0.9**2 + 0.5**2)))


def test_one_update_step_equals_closed_form_every_term():
    # hand-written values, two joints, three basis functions
    e = np.array([0.2, -0.1])
    ed = np.array([-0.5, 0.4])
    pi = 3.0
    eps = ed + pi * e  # [0.1, 0.1]
    g = np.array([0.2, 0.5, 0.3])
    Q = np.array([[10.0, 20.0], [1.0, 2.0], [5.0, 7.0]])
    theta = np.arange(18, dtype=float).reshape(3, 2, 3) / 10.0
    dt, gamma = 0.01, 0.4
    new = ad.update_step(theta, e, ed, eps, g, Q, dt, gamma)
    expect = np.empty_like(theta)
    for i in range(2):
        for n in range(3):
            expect[0, i, n] = theta[0, i, n] + dt * (Q[0, i] * eps[i] * e[i] * g[n] - gamma * theta[0, i, n])
            expect[1, i, n] = theta[1, i, n] + dt * (Q[1, i] * eps[i] * ed[i] * g[n] - gamma * theta[1, i, n])
            expect[2, i, n] = theta[2, i, n] + dt * (Q[2, i] * eps[i] * g[n] - gamma * theta[2, i, n])
    np.testing.assert_allclose(new, expect, rtol=1e-14, atol=1e-16)
    # concrete number for one entry: θ_k[0,1] = 0.1 + 0.01 (10·0.1·0.2·0.5 − 0.4·0.1)
    assert new[0, 0, 1] == pytest.approx(0.1 + 0.01 * (0.1 - 0.04))
    # without forgetting: the seed's laws
    np.testing.assert_allclose(
        ad.update_step(theta, e, ed, eps, g, Q, dt), theta + dt * ad.update_rates(e, ed, eps, g, Q)
    )
    # projection onto the box
    lo = np.array([0.0, 0.0, -0.5])[:, None, None]
    hi = np.array([0.3, 0.9, 0.5])[:, None, None]
    p = ad.project(new, lo, hi)
    assert (p >= lo).all() and (p <= hi).all()
    inside = (new >= lo) & (new <= hi)
    np.testing.assert_array_equal(p[inside], new[inside])


def test_controller_update_matches_closed_form(pendulum):
    """The controller's first compute() applies exactly one Euler step of the laws."""
    N, tau_s, dt, pi = 4, 0.5, 0.002, 6.0
    ctrl = AdaptiveImpedanceController(
        pendulum,
        n_basis=N,
        tau_s=tau_s,
        pi=pi,
        rate_k=[30.0, 40.0],
        rate_d=[3.0, 4.0],
        rate_v=[50.0, 60.0],
        stiffness0=[100.0, 20.0],
        damping0=[5.0, 1.0],
        feedforward0=[0.1, -0.2],
        forgetting=True,
        forgetting_a=0.7,
        forgetting_b=2.0,
        bounds=False,
        tau_model="none",
        max_target_velocity=np.inf,
    )
    q0 = np.array([0.3, -0.2])
    ctrl.reset(q0)
    theta0 = ctrl.theta
    q = np.array([0.35, -0.1])
    v = np.array([0.4, -0.6])
    out = ctrl.compute(q, v, q0, dt)
    e, ed = q - q0, v
    eps = ed + pi * e
    s = math.exp(-dt / tau_s)
    assert ctrl.phase == pytest.approx(s, rel=1e-15)
    g = gaussian_basis(s, ctrl.basis.centres, ctrl.basis.widths)
    gamma = 0.7 / (1 + 2.0 * eps @ eps)
    Q = np.array([[30.0, 40.0], [3.0, 4.0], [50.0, 60.0]])
    expect = theta0 * (1 - dt * gamma) + dt * (Q * np.stack([eps * e, eps * ed, eps]))[:, :, None] * g
    np.testing.assert_allclose(ctrl.theta, expect, rtol=1e-13)
    K, D, V = expect @ g
    np.testing.assert_allclose(out.stiffness, K, rtol=1e-13)
    np.testing.assert_allclose(out.damping, D, rtol=1e-13)
    np.testing.assert_allclose(out.feedforward, V, rtol=1e-13)
    np.testing.assert_allclose(out.tau, -K * e - D * ed - V, rtol=1e-12)
    pendulum.update(q, v)
    assert out.cost == pytest.approx(0.5 * eps @ pendulum.mass_matrix() @ eps, rel=1e-13)


def test_inertia_normalised_rate_formula(pendulum):
    ctrl = AdaptiveImpedanceController(
        pendulum,
        inertia_normalised=True,
        forgetting=False,
        bounds=False,
        tau_model="none",
        freeze_phase=True,
        n_basis=1,
        rate_k=0.0,
        rate_d=0.0,
        rate_v=[2.0, 3.0],
        max_target_velocity=np.inf,
    )
    q0 = np.zeros(2)
    ctrl.reset(q0)
    q = np.array([0.4, 0.9])  # M_ii(q) differs from the reference inertia here
    out = ctrl.compute(q, np.zeros(2), q0, 0.01)
    pendulum.update(q)
    Mii = np.diag(pendulum.mass_matrix())
    eps = ctrl.pi * q
    expected_v = 0.01 * np.array([2.0, 3.0]) * Mii / ctrl.reference_inertia * eps
    np.testing.assert_allclose(out.feedforward, expected_v, rtol=1e-13)


def test_basis_sums_to_one_and_phase_is_exponential():
    b = PhaseBasis(n_basis=10, tau_s=0.7)
    t, dt = 0.0, 0.001
    for k in range(5000):
        g = b.step(dt)
        t += dt
        assert g.shape == (10,) and (g >= 0).all()
        assert g.sum() == pytest.approx(1.0, abs=1e-12)
        if k % 500 == 0:
            assert b.s == pytest.approx(math.exp(-t / 0.7), rel=1e-12)
    assert b.s == pytest.approx(math.exp(-5.0 / 0.7), rel=1e-11)
    for s in np.linspace(0.0, 1.2, 97):
        assert gaussian_basis(s, b.centres, b.widths).sum() == pytest.approx(1.0, abs=1e-12)
    # the basis walks through the centres in order: the argmax index is non-decreasing in time
    b.reset()
    peaks = [int(np.argmax(b.step(0.01))) for _ in range(300)]
    assert peaks == sorted(peaks) and peaks[0] == 0 and peaks[-1] == 9
    frozen = PhaseBasis(5, 1.0, freeze=True)
    g0 = frozen.g.copy()
    frozen.step(1.0)
    assert frozen.s == 1.0
    np.testing.assert_array_equal(frozen.g, g0)
    with pytest.raises(InvalidParameterError):
        PhaseBasis(0)
    with pytest.raises(InvalidParameterError):
        PhaseBasis(3, tau_s=-1.0)


def _persistent(ctrl, steps, e=0.1):
    q0 = np.zeros(2)
    ctrl.reset(q0)
    q = np.full(2, e)
    ks = []
    for _ in range(steps):
        out = ctrl.compute(q, np.zeros(2), q0, 0.001)
        ks.append(out.stiffness.copy())
    return np.array(ks)


def test_persistent_error_grows_stiffness_forgetting_bounds_it(pendulum):
    common = dict(
        tau_model="none",
        freeze_phase=True,
        n_basis=3,
        rate_k=1e4,
        rate_d=0.0,
        rate_v=0.0,
        stiffness0=10.0,
        damping0=1.0,
        max_target_velocity=np.inf,
        pi=10.0,
        sensor_watchdog=False,  # a constant reading under growing torque is what the watchdog flags
    )
    seed = AdaptiveImpedanceController(pendulum, forgetting=False, bounds=False, **common)
    k = _persistent(seed, 2000)
    assert (np.diff(k[:, 0]) > 0).all()
    # no forgetting: linear growth K = K0 + t·Q π e² Σg²
    g = seed.basis.g
    np.testing.assert_allclose(k[-1], 10.0 + 2.0 * 1e4 * 10.0 * 0.01 * (g @ g), rtol=1e-9)
    a, b = 5.0, 1.0
    fg = AdaptiveImpedanceController(
        pendulum, forgetting=True, forgetting_a=a, forgetting_b=b, bounds=False, **common
    )
    k = _persistent(fg, 6000)
    eps = np.full(2, 1.0)  # π e = 10·0.1
    gamma = a / (1 + b * eps @ eps)
    equilibrium = 1e4 * 1.0 * 0.1 * (g @ g) / gamma  # θ* = Q ε e g / γ → K* = θ*ᵀ g
    np.testing.assert_allclose(k[-1], equilibrium, rtol=1e-3)
    assert (k <= equilibrium * (1 + 1e-9)).all()
    assert np.abs(k[-1] - k[-500]).max() < 1e-3 * equilibrium
    bd = AdaptiveImpedanceController(pendulum, forgetting=False, bounds=True, k_max=[50.0, 30.0], **common)
    k = _persistent(bd, 3000)
    assert (k[:, 0] <= 50.0).all() and (k[:, 1] <= 30.0).all()
    np.testing.assert_allclose(k[-1], [50.0, 30.0], rtol=1e-3)  # weights with small g_n arrive last


@pytest.fixture(scope="module")
def shadow():
    return HandModel.shadow_hand()


@pytest.mark.parametrize("forgetting", [False, True])
@pytest.mark.parametrize("bounds", [False, True])
@pytest.mark.parametrize("inertia_normalised", [False, True])
@pytest.mark.parametrize("hand_name", ["pendulum", "shadow"])
def test_fast_path_equals_reference_over_random_sequences(
    request, hand_name, forgetting, bounds, inertia_normalised
):
    """advance()/gains() (in place, base + delta split, cached rates·dt) == the readable law."""
    hand = request.getfixturevalue(hand_name)
    nv = hand.nv
    rng = np.random.default_rng(hash((hand_name, forgetting, bounds, inertia_normalised)) % 2**32)
    m = AdaptiveImpedanceController(hand).reference_inertia
    ctrl = AdaptiveImpedanceController(
        hand,
        n_basis=6,
        tau_s=0.3,
        pi=rng.uniform(2.0, 20.0, nv),
        rate_k=rng.uniform(0.5, 2.0, nv) * 2e5 * m,
        rate_d=rng.uniform(0.5, 2.0, nv) * 1e3 * m,
        rate_v=rng.uniform(0.5, 2.0, nv) * 5e3 * m,
        stiffness0=rng.uniform(0.2, 0.8, (nv, 6)) * m[:, None] * 1e3,  # per-basis: no constant base
        damping0=rng.uniform(0.2, 0.8, nv) * m * 60.0,  # per joint: lives in the base
        inertia_normalised=inertia_normalised,
        forgetting=forgetting,
        forgetting_a=2.0,
        forgetting_b=0.5,
        bounds=bounds,
        k_max=m * 1.5e3,  # tight enough for the bounds to be hit
        d_max=m * 80.0,
        v_max=hand.effort_limit * 0.05,
        tau_model="none",
        stale_after=None,
        max_target_velocity=np.inf,
        sensor_watchdog=False,  # random readings jump; the reference law has no watchdog
    )
    q0 = hand.neutral()
    ctrl.reset(q0)
    theta = ctrl.theta
    lower = np.stack([np.zeros(nv), np.zeros(nv), -ctrl.v_max])
    upper = np.stack([ctrl.k_max, ctrl.d_max, ctrl.v_max])
    hit = 0
    for k in range(300):
        q = np.clip(q0 + rng.normal(scale=0.3, size=nv), hand.lower, hand.upper)
        v = rng.normal(scale=1.0, size=nv)
        q_des = np.clip(q0 + rng.normal(scale=0.3, size=nv), hand.lower, hand.upper)
        v_des = rng.normal(size=nv) if k % 3 == 0 else None
        dt = 0.001 if k % 4 else float(rng.uniform(5e-4, 3e-3))  # constant and varying dt
        out = ctrl.compute(q, v, q_des, dt, v_des)
        e = q - out.q_des
        e_dot = v if v_des is None else v - v_des
        eps = ad.sliding_error(e, e_dot, ctrl.pi)
        M_diag = np.diag(hand.mass_matrix())  # compute left the hand at (q, v)
        theta, prof = ad.controller_step(
            theta, e, e_dot, eps, ctrl.basis.g,
            rates=np.stack([ctrl.rate_k, ctrl.rate_d, ctrl.rate_v]), dt=dt, M_diag=M_diag,
            reference_inertia=ctrl.reference_inertia, inertia_normalised=inertia_normalised,
            forgetting=forgetting, a=2.0, b=0.5, bounds=bounds, lower=lower, upper=upper,
        )  # fmt: skip
        hit += int((theta == lower[:, :, None]).any() or (theta == upper[:, :, None]).any())
        scale = np.abs(theta).max(axis=(1, 2), keepdims=True) + 1e-300
        assert (np.abs(ctrl.theta - theta) / scale).max() <= 1e-12, k
        got = np.stack([out.stiffness, out.damping, out.feedforward])
        assert (np.abs(got - prof) / scale[:, :, 0]).max() <= 1e-12, k
    assert not bounds or hit > 10  # the bounds really acted
