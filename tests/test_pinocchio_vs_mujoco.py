"""Pinocchio (HandModel) and MuJoCo (HandSim) describe the same hand.

At 200+ random in-limit states per hand: M(q), g(q), nonlinear effects and fingertip
positions agree to 1e-9 after the joint map. The Shadow hand's fingertips also match the
facts table's check values (transcribed below; nothing here reads ../shared).
"""

from __future__ import annotations

import numpy as np
import pytest

N_STATES = 210
TOL = 1e-9  # [kg m^2], [N m], [m]

# Check values from the Shadow Hand E facts table (``check_values``), metres.
Q_ZERO_IN_FOREARM = {
    "rh_fftip": [0.033, -0.01, 0.43801],
    "rh_mftip": [0.011, -0.01, 0.44201],
    "rh_rftip": [-0.011, -0.01, 0.43801],
    "rh_lftip": [-0.033, -0.01, 0.42951],
    "rh_thtip": [0.102943, -0.01858, 0.344953],
}
Q_ZERO_IN_PALM = {
    "rh_fftip": [0.033, 0.0, 0.191],
    "rh_mftip": [0.011, 0.0, 0.195],
    "rh_rftip": [-0.011, 0.0, 0.191],
    "rh_lftip": [-0.033, 0.0, 0.1825],
    "rh_thtip": [0.102943, -0.00858, 0.097943],
}
CLOSE_HAND_POSE = {  # menagerie's "close hand" keyframe [rad]; unlisted joints are 0
    "rh_FFJ3": 1.571, "rh_FFJ2": 1.571, "rh_FFJ1": 1.571,
    "rh_MFJ3": 1.571, "rh_MFJ2": 1.571, "rh_MFJ1": 1.571,
    "rh_RFJ3": 1.571, "rh_RFJ2": 1.571, "rh_RFJ1": 1.571,
    "rh_LFJ3": 1.571, "rh_LFJ2": 1.571, "rh_LFJ1": 1.571,
    "rh_THJ5": 0.17, "rh_THJ4": 1.2, "rh_THJ2": 0.61, "rh_THJ1": 0.52,
}  # fmt: skip
CLOSE_HAND_IN_PALM = {
    "rh_fftip": [0.033, -0.01899, 0.070007],
    "rh_mftip": [0.011, -0.01899, 0.074007],
    "rh_rftip": [-0.011, -0.01899, 0.070007],
    "rh_lftip": [-0.033, -0.01899, 0.061507],
    "rh_thtip": [0.014885, -0.07105, 0.087042],
}
CHECK_TOL = 0.5e-3  # [m]


@pytest.fixture(params=["shadow", "allegro"])
def pair(request):
    return request.getfixturevalue(request.param)


def _sweep(pair, random_states):
    """Max abs differences (M, g, nle, tips) over N_STATES random states."""
    hand, sim, _ = pair
    worst = dict.fromkeys(("M", "g", "nle", "tips"), 0.0)
    for q, v in random_states(hand, N_STATES, seed=7):
        hand.update(q, v)
        sim.set_state(q, v)
        worst["M"] = max(worst["M"], np.abs(hand.mass_matrix() - sim.mass_matrix()).max())
        worst["nle"] = max(worst["nle"], np.abs(hand.nonlinear_effects() - sim.bias_force()).max())
        worst["tips"] = max(
            worst["tips"], np.abs(hand.fingertip_positions() - sim.fingertip_positions()).max()
        )
        sim.set_state(q)  # v = 0: qfrc_bias is gravity alone
        worst["g"] = max(worst["g"], np.abs(hand.gravity() - sim.bias_force()).max())
    return worst


def test_dynamics_and_fingertips_agree(pair, random_states):
    worst = _sweep(pair, random_states)
    print(f"{pair.hand.name}: max |ΔM|={worst['M']:.2e} |Δg|={worst['g']:.2e} "
          f"|Δnle|={worst['nle']:.2e} |Δtip|={worst['tips']:.2e}")  # fmt: skip
    assert worst["M"] <= TOL
    assert worst["g"] <= TOL
    assert worst["nle"] <= TOL
    assert worst["tips"] <= TOL


def test_random_states_exercise_the_dynamics(pair, random_states):
    """Guard against a vacuous comparison: the states really produce sizeable M, g and C v."""
    hand, _, _ = pair
    q, v = random_states(hand, 1, seed=7)[0]
    hand.update(q, v)
    assert np.abs(hand.gravity()).max() > 1e-3
    assert np.abs(hand.nonlinear_effects() - hand.gravity()).max() > 1e-5
    assert np.all(q >= hand.lower) and np.all(q <= hand.upper)


def test_armature_matches_by_name(pair):
    hand, sim, _ = pair
    for i, name in enumerate(hand.joint_names):
        dof = sim.model.joint(name).dofadr[0]
        assert sim.model.dof_armature[dof] == pytest.approx(hand.armature[i], abs=0.0)


def test_shadow_armature_is_menagerie_value(shadow):
    np.testing.assert_array_equal(shadow.hand.armature, np.full(24, 0.0002))
    np.testing.assert_array_equal(
        shadow.sim.model.dof_armature[shadow.sim.joint_map.dof_index], np.full(24, 0.0002)
    )


def test_joint_map_by_name(pair, rng):
    hand, sim, _ = pair
    q = hand.random_configuration(rng)
    v = rng.normal(size=hand.nv)
    sim.set_state(q, v)
    for i, name in enumerate(hand.joint_names):
        joint = sim.model.joint(name)
        assert sim.data.qpos[joint.qposadr[0]] == q[i]
        assert sim.data.qvel[joint.dofadr[0]] == v[i]
    state = sim.state()
    np.testing.assert_array_equal(state.q, q)
    np.testing.assert_array_equal(state.v, v)


def _tips_in(hand, frame: str) -> dict[str, np.ndarray]:
    placement = hand.frame_placement(frame)
    return {n: placement.actInv(p) for n, p in zip(hand.tip_frames, hand.fingertip_positions(), strict=True)}


def test_shadow_fingertips_at_zero_match_check_values(shadow):
    hand, sim, _ = shadow
    q = np.zeros(hand.nv)
    hand.update(q)
    sim.set_state(q)
    for name, pos in zip(hand.tip_frames, hand.fingertip_positions(), strict=True):
        np.testing.assert_allclose(pos, Q_ZERO_IN_FOREARM[name], atol=CHECK_TOL, rtol=0)
    for name, pos in zip(hand.tip_frames, sim.fingertip_positions(), strict=True):  # base = world in MuJoCo
        np.testing.assert_allclose(pos, Q_ZERO_IN_FOREARM[name], atol=CHECK_TOL, rtol=0)
    for name, pos in _tips_in(hand, "rh_palm").items():
        np.testing.assert_allclose(pos, Q_ZERO_IN_PALM[name], atol=CHECK_TOL, rtol=0)


def test_shadow_fingertips_close_hand_match_check_values(shadow):
    hand, sim, _ = shadow
    q = np.zeros(hand.nv)
    for name, value in CLOSE_HAND_POSE.items():
        q[hand.joint_index(name)] = value
    q = np.clip(q, hand.lower, hand.upper)  # 1.571 is a hair above the J1..J3 limit pi/2
    hand.update(q)
    sim.set_state(q)
    for name, pos in _tips_in(hand, "rh_palm").items():
        np.testing.assert_allclose(pos, CLOSE_HAND_IN_PALM[name], atol=CHECK_TOL, rtol=0)
    np.testing.assert_allclose(hand.fingertip_positions(), sim.fingertip_positions(), atol=TOL, rtol=0)
