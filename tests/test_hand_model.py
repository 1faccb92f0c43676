"""HandModel on its own: algebraic identities, loaders, bad input, the CLI's info."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from compliant_hand import cli
from compliant_hand.exceptions import InvalidStateError, ModelLoadError, UnknownNameError
from compliant_hand.hand_model import HandModel, balance_urdf_inertias, check_vector

MODELS = Path(__file__).resolve().parent / "models"
PENDULUM_URDF = MODELS / "pendulum2.urdf"
PENDULUM_MJCF = MODELS / "pendulum2.xml"
PENDULUM_ARMATURE = 0.01  # as in the ``pendulum`` fixture and pendulum2.xml

N_ALGEBRA = 25


@pytest.fixture(params=["shadow", "allegro"])
def hand(request) -> HandModel:
    return request.getfixturevalue(request.param).hand


# ---------------------------------------------------------------- algebraic checks
def test_mass_matrix_symmetric_positive_definite(hand, random_states):
    for q, v in random_states(hand, N_ALGEBRA, seed=11):
        M = hand.update(q, v).mass_matrix()
        assert M.shape == (hand.nv, hand.nv)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0.0
        np.linalg.cholesky(M)


def test_gravity_is_gradient_of_potential_energy(hand, random_states):
    h = 1e-6
    for q, _ in random_states(hand, 10, seed=12):
        g = hand.update(q).gravity()
        fd = np.empty(hand.nv)
        for i in range(hand.nv):
            dq = np.zeros(hand.nv)
            dq[i] = h
            fd[i] = (hand.update(q + dq).potential_energy() - hand.update(q - dq).potential_energy()) / (
                2 * h
            )
        np.testing.assert_allclose(g, fd, atol=1e-8, rtol=1e-6)


def test_rnea_equals_mass_matrix_times_a_plus_nle(hand, random_states):
    gen = np.random.default_rng(13)
    data = hand.model.createData()
    for q, v in random_states(hand, N_ALGEBRA, seed=13):
        a = gen.uniform(-10, 10, hand.nv)
        hand.update(q, v)
        tau = pin.rnea(hand.model, data, q, v, a)
        np.testing.assert_allclose(tau, hand.mass_matrix() @ a + hand.nonlinear_effects(), atol=1e-12, rtol=0)


def test_coriolis_matrix_consistent_with_nle(hand, random_states):
    for q, v in random_states(hand, 5, seed=14):
        hand.update(q, v)
        np.testing.assert_allclose(hand.coriolis() @ v + hand.gravity(), hand.nonlinear_effects(), atol=1e-12)


def _max_rel_err(got, ref):
    return float(np.abs(got - ref).max() / np.abs(ref).max())


def test_coriolis_matrix_is_christoffel_consistent(hand, random_states):
    """C(q, v) w == C(q, w) v: the polarization behind inertial_torque (a Pinocchio release
    with another factorization of C fails here, and inertial_torque would be wrong)."""
    data = hand.model.createData()
    gen = np.random.default_rng(16)
    for q, v in random_states(hand, N_ALGEBRA, seed=16):
        w = gen.uniform(-3, 3, hand.nv)
        Cv_w = pin.computeCoriolisMatrix(hand.model, data, q, v) @ w
        Cw_v = pin.computeCoriolisMatrix(hand.model, data, q, w) @ v
        assert _max_rel_err(Cw_v, Cv_w) < 1e-12


def test_inertial_torque_equals_mass_and_coriolis_products(hand, random_states):
    gen = np.random.default_rng(17)
    data = hand.model.createData()
    for q, v in random_states(hand, N_ALGEBRA, seed=17):
        a, w = gen.uniform(-10, 10, hand.nv), gen.uniform(-3, 3, hand.nv)
        hand.update(q, v)
        expected = hand.mass_matrix() @ a + hand.coriolis() @ w
        assert _max_rel_err(hand.inertial_torque(a, w), expected) < 1e-12
        # w = v: inverse dynamics less gravity
        expected = pin.rnea(hand.model, data, q, v, a) - hand.gravity()
        assert _max_rel_err(hand.inertial_torque(a, v), expected) < 1e-12


def test_update_defaults_to_zero_velocity(pendulum):
    q = np.array([0.3, -0.7])
    pendulum.update(q)
    np.testing.assert_array_equal(pendulum.v, np.zeros(2))
    np.testing.assert_allclose(pendulum.nonlinear_effects(), pendulum.gravity(), atol=1e-15)


def test_reads_are_copies_and_state_is_read_only(pendulum):
    pendulum.update([0.1, 0.2], [0.3, 0.4])
    M = pendulum.mass_matrix()
    M[0, 0] = 1e6
    assert pendulum.mass_matrix()[0, 0] != 1e6
    with pytest.raises(ValueError):
        pendulum.q[0] = 1.0


def test_pendulum_closed_form_gravity(pendulum):
    """Gravity torque of the hanging two-link pendulum, by hand."""
    q = np.array([0.4, -0.9])
    g = pendulum.update(q).gravity()
    m1, c1, l1, m2, c2 = 1.0, 0.25, 0.5, 0.5, 0.2
    g2 = m2 * 9.81 * c2 * np.sin(q[0] + q[1])
    g1 = (m1 * c1 + m2 * l1) * 9.81 * np.sin(q[0]) + g2
    np.testing.assert_allclose(g, [g1, g2], atol=1e-12)


# ---------------------------------------------------------------- loaders
def test_shadow_loader_facts(shadow):
    hand = shadow.hand
    assert hand.nv == 24
    assert hand.tip_frames == ("rh_fftip", "rh_mftip", "rh_rftip", "rh_lftip", "rh_thtip")
    assert set(hand.joint_names) == {
        f"rh_{n}" for n in ["WRJ2", "WRJ1", "LFJ5", "THJ5"]
        + [f"{f}J{i}" for f in ("FF", "MF", "RF", "LF") for i in (4, 3, 2, 1)]
        + [f"THJ{i}" for i in (4, 3, 2, 1)]
    }  # fmt: skip
    assert hand.effort_limit[hand.joint_index("rh_WRJ1")] == 30.0
    assert hand.effort_limit[hand.joint_index("rh_THJ1")] == 1.0
    assert hand.damping[hand.joint_index("rh_THJ5")] == 0.2
    assert hand.damping[hand.joint_index("rh_FFJ3")] == 0.1
    assert np.all(hand.lower < hand.upper)
    np.testing.assert_allclose(hand.gravity_vector, [0, 0, -9.81])
    assert ("rh_forearm", "rh_wrist") in hand.collision_exclude
    assert len(hand.coupled_pairs) == 4
    # hand mass from the wrist outwards (tip masses folded into the distal links): 0.794 kg
    wrist = hand.model.getJointId("rh_WRJ2")
    moving = sum(hand.model.inertias[j].mass for j in range(1, hand.model.njoints) if j >= wrist)
    assert moving == pytest.approx(0.794, abs=1e-6)


def test_allegro_loader_warns_about_balanced_inertias(allegro):
    hand = allegro.hand
    assert hand.nv == 16
    assert len(hand.tip_frames) == 4
    assert hand.balanced_links
    assert any(
        "balanceinertia" in w and all(n in w for n in hand.balanced_links) for w in allegro.load_warnings
    )


def test_balanced_inertias_satisfy_triangle_inequality(allegro):
    for j in range(1, allegro.hand.model.njoints):
        moments = np.sort(np.linalg.eigvalsh(allegro.hand.model.inertias[j].inertia))
        assert moments[0] + moments[1] >= moments[2] - 1e-15


def test_balance_urdf_inertias_leaves_valid_links_alone():
    text = PENDULUM_URDF.read_text()
    out, changed = balance_urdf_inertias(text, "pendulum2.urdf")
    assert changed == [] and out is text
    bad = text.replace('ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"',
                       'ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.005"')  # fmt: skip
    out, changed = balance_urdf_inertias(bad)
    assert changed == ["link1"]
    assert 'ixx="0.00233' in out


def test_from_mjcf_equals_from_urdf_plus_armature(pendulum, random_states):
    twin = HandModel.from_mjcf(PENDULUM_MJCF)
    assert twin.joint_names == pendulum.joint_names
    assert twin.tip_frames == pendulum.tip_frames == ("tip",)
    np.testing.assert_array_equal(twin.armature, np.full(2, PENDULUM_ARMATURE))
    np.testing.assert_array_equal(pendulum.armature, twin.armature)
    np.testing.assert_array_equal(twin.lower, pendulum.lower)
    np.testing.assert_array_equal(twin.upper, pendulum.upper)
    np.testing.assert_array_equal(twin.effort_limit, pendulum.effort_limit)
    for q, v in random_states(pendulum, 20, seed=15):
        pendulum.update(q, v)
        twin.update(q, v)
        np.testing.assert_allclose(twin.mass_matrix(), pendulum.mass_matrix(), atol=1e-12, rtol=0)
        np.testing.assert_allclose(twin.gravity(), pendulum.gravity(), atol=1e-12, rtol=0)
        np.testing.assert_allclose(twin.nonlinear_effects(), pendulum.nonlinear_effects(), atol=1e-12, rtol=0)
        np.testing.assert_allclose(
            twin.fingertip_positions(), pendulum.fingertip_positions(), atol=1e-12, rtol=0
        )


def test_armature_enters_the_mass_matrix(pendulum):
    bare = HandModel.from_urdf(PENDULUM_URDF)
    q = np.array([0.2, 0.5])
    diff = pendulum.update(q).mass_matrix() - bare.update(q).mass_matrix()
    np.testing.assert_allclose(diff, PENDULUM_ARMATURE * np.eye(2), atol=1e-15)


def test_from_pinocchio_copies_the_model():
    user_model = pin.buildModelFromUrdf(str(PENDULUM_URDF))
    hand = HandModel.from_pinocchio(user_model)
    assert hand.model is not user_model
    assert hand.joint_names == ("j1", "j2") and hand.tip_frames == ("tip",)
    user_model.armature = np.array([5.0, 5.0])  # the user's later edits do not leak in ...
    assert np.all(hand.armature == 0.0)
    hand.set_armature(0.3)  # ... and the hand's do not leak out
    np.testing.assert_array_equal(user_model.armature, [5.0, 5.0])
    q = np.array([0.1, -0.2])
    data = user_model.createData()
    user_model.armature = np.zeros(2)
    np.testing.assert_allclose(
        hand.update(q).mass_matrix() - 0.3 * np.eye(2), pin.crba(user_model, data, q), atol=1e-14
    )


def test_from_pinocchio_rejects_non_models_and_free_flyers():
    with pytest.raises(ModelLoadError, match="pinocchio.Model"):
        HandModel.from_pinocchio("not a model")
    free = pin.buildModelFromUrdf(str(PENDULUM_URDF), pin.JointModelFreeFlyer())
    with pytest.raises(ModelLoadError, match="nq == nv"):
        HandModel.from_pinocchio(free)


def test_unknown_tip_frame_lists_valid_names():
    with pytest.raises(UnknownNameError, match="no_such_tip.*valid:.*tip"):
        HandModel.from_urdf(PENDULUM_URDF, tip_frames=["no_such_tip"])


def test_set_gravity_rotates_gravity(pendulum):
    pendulum.set_gravity([9.81, 0, 0])  # gravity along +x: the hanging pendulum is pulled sideways
    g = pendulum.update(np.zeros(2)).gravity()
    assert abs(g[0]) > 1.0


# ---------------------------------------------------------------- bad input
def test_missing_urdf_names_the_file(tmp_path):
    path = tmp_path / "nowhere.urdf"
    with pytest.raises(ModelLoadError, match="not found") as info:
        HandModel.from_urdf(path)
    assert str(path) in str(info.value)


def test_malformed_urdf_names_the_file_and_the_problem(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ModelLoadError, match="malformed URDF XML: mismatched tag") as info:
        HandModel.from_urdf(path)
    assert str(path) in str(info.value)


def test_invalid_urdf_tree_names_the_file(tmp_path):
    path = tmp_path / "dangling.urdf"
    path.write_text(
        "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/>"
        "<child link='nope'/><axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/>"
        "</joint></robot>"
    )
    with pytest.raises(ModelLoadError, match="not contain a valid URDF") as info:
        HandModel.from_urdf(path)
    assert str(path) in str(info.value)


def test_missing_and_malformed_mjcf(tmp_path):
    with pytest.raises(ModelLoadError, match="MJCF file not found"):
        HandModel.from_mjcf(tmp_path / "none.xml")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody></mujoco>")
    with pytest.raises(ModelLoadError, match="malformed MJCF") as info:
        HandModel.from_mjcf(bad)
    assert str(bad) in str(info.value)


@pytest.mark.parametrize("which", ["q", "v"])
@pytest.mark.parametrize("bad", ["short", "long", "nan", "inf", "matrix"])
def test_bad_state_raises_value_error_naming_size(shadow, which, bad):
    hand = shadow.hand
    good = np.zeros(hand.nv)
    value = {
        "short": np.zeros(hand.nv - 1),
        "long": np.zeros(hand.nv + 1),
        "nan": np.where(np.arange(hand.nv) == 3, np.nan, 0.0),
        "inf": np.where(np.arange(hand.nv) == 5, np.inf, 0.0),
        "matrix": np.zeros((hand.nv, 1)),
    }[bad]
    args = (value, good) if which == "q" else (good, value)
    with pytest.raises(ValueError, match=rf"{which}\b.*\b24\b") as info:
        hand.update(*args)
    assert isinstance(info.value, InvalidStateError)


def test_reads_before_update_raise():
    fresh = HandModel.from_urdf(PENDULUM_URDF)
    for read in (fresh.mass_matrix, fresh.gravity, fresh.nonlinear_effects, fresh.fingertip_positions):
        with pytest.raises(InvalidStateError, match="update"):
            read()


def test_bad_armature_rejected(pendulum):
    with pytest.raises(ValueError):
        pendulum.set_armature(-1.0)
    with pytest.raises(ValueError):
        pendulum.set_armature([0.1, 0.2, 0.3])


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=6))
def test_check_vector_accepts_exactly_finite_vectors_of_the_size(values):
    arr = np.array(values, dtype=float)
    if len(values) == 3 and np.isfinite(arr).all():
        out = check_vector(values, 3, "x")
        np.testing.assert_array_equal(out, arr)
        assert out.dtype == np.float64
    else:
        with pytest.raises(ValueError, match="3"):
            check_vector(values, 3, "x")


# ---------------------------------------------------------------- CLI
def test_cli_info_shadow(capsys):
    assert cli.main(["info"]) == 0
    out = capsys.readouterr().out
    assert "24 DoF" in out
    for name in ("rh_WRJ2", "rh_FFJ1", "rh_LFJ5", "rh_THJ1"):
        assert name in out
    assert "lower" in out and "effort" in out
    assert len([line for line in out.splitlines() if "rh_" in line and "J" in line.split()[1]]) == 24


def test_cli_info_allegro(capsys):
    assert cli.main(["info", "--hand", "allegro"]) == 0
    captured = capsys.readouterr()
    assert "16 DoF" in captured.out
    assert "warning:" in captured.err


def test_cli_unknown_hand(capsys):
    assert cli.main(["info", "--hand", "nope"]) == 2
    assert "unknown hand" in capsys.readouterr().err


# ---------------------------------------------------------------- descriptions and effort limits
def test_loaders_record_the_description(shadow, tmp_path):
    assert shadow.hand.description.kind == "urdf" and shadow.hand.description.path.name.endswith(".urdf")
    assert HandModel.from_mjcf(PENDULUM_MJCF).description.kind == "mjcf"
    assert HandModel.from_pinocchio(pin.buildModelFromUrdf(str(PENDULUM_URDF))).description is None


def test_effort_limits_from_the_actuators_and_a_warning_where_none(tmp_path):
    text = PENDULUM_MJCF.read_text()
    bare = tmp_path / "no_actuators.xml"
    bare.write_text(text.split("<actuator>")[0].replace('actuatorfrcrange="-10 10"', "") + "</mujoco>")
    with pytest.warns(UserWarning, match=r"no effort limit for joints \['j2'\].*effort_limit="):
        hand = HandModel.from_mjcf(bare)
    np.testing.assert_array_equal(hand.effort_limit, [20.0, np.inf])  # j1 keeps its actuatorfrcrange
    hand = HandModel.from_mjcf(bare, effort_limit={"j2": 3.0})
    np.testing.assert_array_equal(hand.effort_limit, [20.0, 3.0])
    hand.set_effort_limit(5.0)
    np.testing.assert_array_equal(hand.effort_limit, [5.0, 5.0])
    with pytest.raises(InvalidStateError, match="effort limits must be > 0"):
        hand.set_effort_limit([1.0, -1.0])
    with pytest.raises(UnknownNameError, match="nope"):
        hand.set_effort_limit({"nope": 1.0})


def test_hand_model_pickles_and_updates_alike_after_loading():
    import pickle

    hand = HandModel.shadow_hand()
    copy = pickle.loads(pickle.dumps(hand))
    rng = np.random.default_rng(5)
    q, v = hand.random_configuration(rng), rng.normal(size=hand.nv)
    a, b = hand.update(q, v), copy.update(q, v)
    assert np.array_equal(a.mass_matrix(), b.mass_matrix()) and np.array_equal(a.gravity(), b.gravity())
    bad = q.copy()
    bad[3] = np.nan
    with pytest.raises(InvalidStateError, match="q"):
        copy.update(bad, v)


@pytest.mark.parametrize("mode", ["numpy", "auto"])
def test_update_finiteness_test_on_both_paths(monkeypatch, mode):
    """The compiled test (x·0) and the numpy one (q·v) accept and refuse the same states."""
    from compliant_hand.hand_model import jit

    monkeypatch.setenv(jit.ENV, mode)
    hand = HandModel.shadow_hand()
    q, v = hand.neutral(), np.zeros(hand.nv)
    hand.update(q, v)  # binds the test
    assert (hand._all_finite is None) == (mode == "numpy" or not jit.kernels_enabled())
    big = np.full(hand.nv, 1e200)  # finite, but q·v overflows: accepted
    with np.errstate(over="ignore"):
        hand.update(big, big)
    assert np.array_equal(hand.v, big) and np.array_equal(hand.q, big)
    for bad in (np.nan, np.inf, -np.inf):
        for which in ("q", "v"):
            x, y = q.copy(), v.copy()
            (x if which == "q" else y)[5] = bad
            with pytest.raises(InvalidStateError, match=which):
                hand.update(x, y)
