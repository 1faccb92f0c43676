"""The cheaper paths of HandModel (speed issue #12) keep their contracts.

* ``update`` tests finiteness with one dot product q·v (no floating-point warnings, the
  errors of :func:`check_vector`); ``mass_matrix()``/``gravity()`` first hand out the
  copies Pinocchio returned, later calls copy the buffers, as before.
* :meth:`HandModel.inertial_torque` (two RNEA passes) leaves the update's results alone
  and checks its inputs; ``tau_model="reference_dynamics"`` is built on it.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest

from compliant_hand.controllers.model_terms import MODEL_TERMS
from compliant_hand.exceptions import InvalidStateError
from compliant_hand.hand_model import check_vector


def test_one_dot_product_tests_every_entry():
    """HandModel.update's test: q·v is finite iff all entries of q and v are (short of an
    overflow), and np.vdot raises no floating-point warning on inf·0 or inf − inf."""
    gen = np.random.default_rng(0)
    special = np.array([np.nan, -np.nan, np.inf, -np.inf, 0.0, -0.0, 5e-324, 1.0, -1.0])
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")
        for n in (1, 2, 16, 24):
            for _ in range(300):
                q, v = gen.uniform(-10, 10, n), gen.uniform(-10, 10, n)
                for x in (q, v):
                    some = gen.random(n) < 0.15
                    x[some] = gen.choice(special, size=int(some.sum()))
                finite = bool(np.isfinite(q).all() and np.isfinite(v).all())
                assert math.isfinite(np.vdot(q, v)) == finite


@pytest.mark.parametrize("which", ["q", "v"])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_update_rejects_non_finite_without_floating_point_warnings(shadow, which, value):
    hand = shadow.hand
    q, v = hand.neutral(), np.zeros(hand.nv)
    hand.update(q, v)
    bad = (q if which == "q" else v).copy()
    bad[[2, 7]] = value
    args = (bad, v) if which == "q" else (q, bad)
    with pytest.raises(InvalidStateError) as expected:
        check_vector(bad, hand.nv, which)
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")
        with pytest.raises(InvalidStateError) as got:
            hand.update(*args)
    assert str(got.value) == str(expected.value)
    assert np.array_equal(hand.q, q) and np.array_equal(hand.v, v)  # the last good state stays


def test_update_keeps_immutable_copies(shadow):
    hand = shadow.hand
    q, v = hand.neutral(), np.full(hand.nv, 0.5)
    hand.update(q, v)
    q_before, v_before = q.copy(), v.copy()
    q[:] = 1.0
    v[:] = -1.0
    assert np.array_equal(hand.q, q_before) and np.array_equal(hand.v, v_before)
    for state in (hand.q, hand.v):
        with pytest.raises(ValueError):
            state.setflags(write=True)


def test_huge_finite_states_are_accepted(pendulum):
    big = np.full(2, 1e200)  # q·v overflows: the full checks pass it (numpy warns of the overflow)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        pendulum.update(big, -big)
    assert np.array_equal(pendulum.q, big) and np.array_equal(pendulum.v, -big)
    assert not pendulum.q.flags.writeable and not pendulum.v.flags.writeable


def test_first_reads_are_pinocchio_copies_later_reads_copy_the_buffer(pendulum):
    pendulum.update([0.1, 0.2], [0.3, 0.4])
    M1, g1 = pendulum.mass_matrix(), pendulum.gravity()
    M2, g2 = pendulum.mass_matrix(), pendulum.gravity()
    for first, second, buffer in ((M1, M2, pendulum.data.M), (g1, g2, pendulum.data.g)):
        assert first.tobytes() == second.tobytes() == np.ascontiguousarray(buffer).tobytes()
        assert not np.shares_memory(first, second) and not np.shares_memory(first, buffer)
        assert first.flags.c_contiguous and first.flags.owndata and first.flags.writeable
    M1[0, 0] = g1[0] = 1e6  # the caller's arrays: nothing else changes
    assert pendulum.mass_matrix()[0, 0] != 1e6 and pendulum.gravity()[0] != 1e6
    # a write into the buffer (copy=False) shows in later copies, as it always did
    pendulum.update([0.3, 0.1], [0.0, 0.0])
    pendulum.mass_matrix(copy=False)[1, 1] = 7.0
    pendulum.gravity(copy=False)[1] = 8.0
    assert pendulum.mass_matrix()[1, 1] == 7.0 and pendulum.gravity()[1] == 8.0
    pendulum._updated = False  # what a caller that reused hand.data does
    for read in (pendulum.mass_matrix, pendulum.gravity):
        with pytest.raises(InvalidStateError, match="update"):
            read()


def test_inertial_torque_leaves_the_update_alone(shadow, random_states):
    hand = shadow.hand
    gen = np.random.default_rng(5)
    for q, v in random_states(hand, 3, seed=5):
        hand.update(q, v)
        M, g = hand.mass_matrix(copy=False).copy(), hand.gravity(copy=False).copy()
        nle, C, tips = hand.nonlinear_effects(), hand.coriolis(), hand.fingertip_positions()
        a, w = gen.normal(size=hand.nv), gen.normal(size=hand.nv)
        first = hand.inertial_torque(a, w)
        assert np.array_equal(hand.mass_matrix(), M) and np.array_equal(hand.gravity(), g)
        assert np.array_equal(hand.nonlinear_effects(), nle) and np.array_equal(hand.coriolis(), C)
        assert np.array_equal(hand.fingertip_positions(), tips)
        assert np.array_equal(hand.inertial_torque(a, w), first)  # same state, same numbers
        assert np.array_equal(hand.inertial_torque(list(a), list(w)), first)


def test_inertial_torque_checks_its_inputs(pendulum):
    fresh_a, fresh_w = np.zeros(2), np.zeros(2)
    with pytest.raises(InvalidStateError, match="update"):
        pendulum.inertial_torque(fresh_a, fresh_w)
    pendulum.update([0.1, 0.2], [0.3, 0.4])
    for a, w, name in (
        ([0.0, np.nan], fresh_w, "a"),
        (fresh_a, np.array([np.inf, 0.0]), "w"),
        (np.zeros(3), fresh_w, "a"),
        (fresh_a, np.zeros((2, 1)), "w"),
        ("x", fresh_w, "a"),
    ):
        with pytest.raises(InvalidStateError, match=rf"^{name}\b.*\b2\b"):
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                pendulum.inertial_torque(a, w)


@pytest.mark.parametrize("which", ["shadow", "allegro"])
def test_reference_dynamics_term_equals_the_matrix_formula(request, which, random_states):
    hand = request.getfixturevalue(which).hand
    term = MODEL_TERMS["reference_dynamics"]
    gen = np.random.default_rng(6)
    pi = np.full(hand.nv, 7.0)
    for q, v in random_states(hand, 10, seed=6):
        hand.update(q, v)
        e, e_dot, v_des, a_des = (gen.normal(scale=0.1, size=hand.nv) for _ in range(4))
        M = hand.mass_matrix(copy=False)
        for vd, ad in ((v_des, a_des), (None, None)):
            tau = term(hand, M, e, e_dot, vd, ad, pi)
            qr_dot = (0.0 if vd is None else vd) - pi * e
            qr_ddot = (0.0 if ad is None else ad) - pi * e_dot
            expected = M @ qr_ddot + hand.coriolis() @ qr_dot + hand.gravity()
            assert np.abs(tau - expected).max() <= 1e-12 * np.abs(expected).max()
        hand.update(q, v)
        term(hand, M, e, e_dot, v_des, a_des, pi)
        assert hand._lazy == 0  # no Coriolis matrix (nor other lazy term) was formed
        data = hand.model.createData()
        np.testing.assert_array_equal(hand.mass_matrix(copy=False), pin.crba(hand.model, data, q))
