"""Property tests: any finite state/target gives a finite torque within the effort limits."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from compliant_hand import HandModel
from compliant_hand.controllers import (
    AdaptiveImpedanceController,
    FixedImpedanceController,
    PositionController,
)

HAND = HandModel.shadow_hand()
NV = HAND.nv
CONTROLLERS = [
    AdaptiveImpedanceController(HAND),
    AdaptiveImpedanceController.seed_exact(HAND),
    AdaptiveImpedanceController(HAND, tau_model="reference_dynamics", inertia_normalised=True),
    FixedImpedanceController(HAND, tau_model="reference_dynamics"),
    PositionController(HAND),
]
LIMIT = HAND.effort_limit

finite = st.floats(min_value=-50.0, max_value=50.0, allow_nan=False, allow_infinity=False)
vec = st.lists(finite, min_size=NV, max_size=NV).map(np.array)
special = st.sampled_from([np.nan, np.inf, -np.inf, 1e300, -1e300])
target = st.lists(st.one_of(finite, special), min_size=NV, max_size=NV).map(np.array)
common = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _check(out):
    assert np.isfinite(out.tau).all()
    assert (np.abs(out.tau) <= LIMIT).all()
    assert np.isfinite(out.cost)


@common
@given(q=vec, v=vec, q_des=vec, v_des=vec, steps=st.integers(1, 5), dt=st.floats(1e-4, 0.01))
def test_finite_inputs_give_bounded_finite_torque(q, v, q_des, v_des, steps, dt):
    for ctrl in CONTROLLERS:
        ctrl.reset(HAND.neutral())
        for _ in range(steps):
            _check(ctrl.compute(q, v, q_des, dt, v_des))


@common
@given(q=vec, v=vec, q_des=target, n=st.integers(1, 4))
def test_nonfinite_targets_are_filtered(q, v, q_des, n):
    for ctrl in CONTROLLERS:
        ctrl.reset(HAND.neutral())
        for _ in range(n):
            out = ctrl.compute(q, v, q_des, 0.001)
            _check(out)
            assert np.isfinite(out.q_des).all()
            assert (out.q_des >= HAND.lower).all() and (out.q_des <= HAND.upper).all()
        bad = int(np.count_nonzero(~np.isfinite(q_des)))
        assert ctrl.target_filter.counters()["nonfinite"] == n * bad
