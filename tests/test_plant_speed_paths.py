"""The plant side's fast paths: contact arrays, compiled entry points, the recorder's contact rows.

The contact arrays kernel must give exactly what the numpy reference (``mj_contactForce``'s
decoding, then ``einsum`` with the contact frames) gives, for pyramidal and elliptic cones;
the entry points that skip numba's type dispatch must still refuse a wrong dtype and read
strided arrays correctly; the recorder must log the same contact rows from arrays as from
:class:`Contact` records.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from compliant_hand.controllers.registry import make_controller
from compliant_hand.hand_model import HandModel, jit
from compliant_hand.rollout import EpisodeRecorder
from compliant_hand.scenarios import make_task
from compliant_hand.sim import HandSim
from compliant_hand.sim.contact import ContactArrays, ContactReadout

numba = pytest.importorskip("numba", reason="the compiled kernels need the 'fast' extra (numba)")


def _drive(task, steps: int, every: int):
    """Run ``task`` with the adaptive controller on its reference; yield every ``every`` steps."""
    ctrl = make_controller("adaptive", task.hand)
    task.reset()
    ctrl.reset(task.q0)
    state = task.sim.state()
    dt = task.sim.timestep
    for k in range(steps):
        task.apply_events(k * dt)
        out = ctrl.compute(state.q, state.v, task.reference(k * dt), dt)
        state = task.sim.step(out.tau)
        if k % every == 0:
            yield k, state, out


@pytest.mark.parametrize("cone", ["pyramidal", "elliptic"])
@pytest.mark.parametrize("task_name", ["grasp_cube", "turn_cap", "touch_mouse"])
def test_contact_arrays_kernel_equals_numpy_reference(task_name, cone):
    task = make_task(task_name)
    model = task.sim.model
    if cone == "elliptic":
        model.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    readout = ContactReadout(model, task.sim.data, task._is_hand_body, task.body_region, task.is_object)
    assert readout._kernels is not None
    compared = 0
    for _, _, _ in _drive(task, int(task.spec.duration * 1000), 1):
        fast, ref = readout.arrays(), readout._arrays_numpy()
        if ref is None:
            assert fast is None
            continue
        for name, a, b in zip(ContactArrays._fields, fast, ref, strict=True):
            a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
            assert a.shape == b.shape and a.tobytes() == b.tobytes(), name  # bits: the sign of zero too
        compared += 1
    assert compared > 100  # the fingers did touch something


def test_contacts_built_from_arrays_are_the_records():
    task = make_task("grasp_cube")
    for _ in _drive(task, 1500, 500):
        pass
    contacts = task.hand_object_contacts()
    arrays = task.contact_arrays()
    assert contacts and len(contacts) == len(arrays.normal_force)
    for c, h, o, p, n, f, fn in zip(
        contacts, arrays.hand_body, arrays.other_body, arrays.position, arrays.normal, arrays.force,
        arrays.normal_force, strict=True,
    ):  # fmt: skip
        assert (c.body1_id, c.body2_id) == (h, o) and c.normal_force == fn
        assert np.array_equal(c.position, p) and np.array_equal(c.normal, n) and np.array_equal(c.force, f)
        assert c.force @ c.normal == pytest.approx(fn, rel=1e-9, abs=1e-12)  # the normal part is fn


def test_recorder_rows_from_arrays_equal_rows_from_records():
    task = make_task("grasp_ball")
    rows = {"arrays": EpisodeRecorder(task, 100), "records": EpisodeRecorder(task, 100)}
    for k, state, out in _drive(task, 2000, 100):
        rows["arrays"].sample(k * 1e-3, state.q, state.v, out, task.contact_arrays())
        rows["records"].sample(k * 1e-3, state.q, state.v, out, task.hand_object_contacts())
    a, b = rows["arrays"].arrays(), rows["records"].arrays()
    assert len(a["contact_t"]) > 0
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    # the object-frame position is R^T (p - o), as a hand computation of the last sample says
    data = task.sim.data
    rot, org = data.xmat[task.object_ids[0]].reshape(3, 3), data.xpos[task.object_ids[0]]
    last = task.contact_arrays()
    rec = EpisodeRecorder(task, 1)
    rec.sample(0.0, state.q, state.v, out, last)
    got = rec.arrays()["contact_pos_obj"]
    np.testing.assert_allclose(got, [rot.T @ (p - org) for p in last.position], rtol=0, atol=1e-15)


def test_compiled_entry_refuses_other_dtypes_and_reads_strided_arrays():
    from compliant_hand.sim import kernels

    hand = HandModel.shadow_hand()
    sim = HandSim(hand)
    assert sim._fast_ctrl
    with pytest.raises(TypeError):
        sim._set_ctrl(np.zeros(hand.nv, dtype=np.float32), sim._perm_ids, sim._lo_hi, sim._ctrl)
    entry = jit.compiled_entry(
        kernels.read_state, sim._qpos, sim._qvel, sim._state_index, np.zeros(3), np.zeros(3)
    )
    assert callable(entry)
    # a strided torque (every other entry of a longer array) drives the plant like its copy
    rng = np.random.default_rng(0)
    wide = np.zeros(2 * hand.nv)
    wide[::2] = rng.uniform(-0.5, 0.5, hand.nv) * hand.effort_limit
    strided = wide[::2]
    assert not strided.flags.c_contiguous
    other = HandSim(hand)
    for s in (sim, other):
        s.reset(hand.neutral())
    for _ in range(20):
        a, b = sim.step(strided), other.step(strided.copy())
        assert np.array_equal(a.q, b.q) and np.array_equal(a.v, b.v)
        assert np.array_equal(sim.data.ctrl, other.data.ctrl)


def test_nstep_steps_the_plant_n_times():
    hand = HandModel.shadow_hand()
    once, many = HandSim(hand), HandSim(hand)
    for s in (once, many):
        s.reset(hand.neutral())
    tau = 0.1 * hand.effort_limit
    for _ in range(3):
        a = once.step(tau)
    b = many.step(tau, nstep=3)
    assert np.array_equal(a.q, b.q) and a.t == b.t == pytest.approx(3 * once.timestep)
    assert many.step(tau, nstep=0).t == b.t  # no step


def test_contact_readout_refuses_buffers_it_would_misread():
    from compliant_hand.exceptions import InvalidParameterError

    task = make_task("grasp_cube")
    for _ in _drive(task, 1500, 1500):
        pass
    readout, ncon = task.contact_readout, task.sim.data.ncon
    assert ncon > 0
    good_acc, good_out = np.zeros((2, 6)), np.zeros(ncon)
    assert readout.read(good_acc, good_out) > 0
    bad = [
        (np.zeros((2, 6), dtype=np.int64), good_out),  # same item size, other dtype
        (np.zeros((2, 6, 1)), good_out),
        (np.zeros((3, 6)), good_out),
        (good_acc, np.zeros(ncon - 1)),  # too short: the kernel would write past its end
        (good_acc, np.zeros((ncon, 1))),
    ]
    for acc, out in bad:
        with pytest.raises(InvalidParameterError, match="ContactReadout.read"):
            readout.read(acc, out)


def test_trusted_update_in_the_loop_changes_nothing(monkeypatch):
    """run_episode without hooks updates the model from the plant's state without re-checking it."""
    from compliant_hand.hooks import PassThrough
    from compliant_hand.rollout import run_episode

    task = make_task("grasp_cube")
    ctrl = make_controller("adaptive", task.hand)
    cls = type(task.hand)
    trusted, calls = cls.update_trusted, []

    def counting(self, q, v):
        assert (
            q.dtype == np.float64 and q.shape == (self.nv,) and np.isfinite(q).all() and np.isfinite(v).all()
        )
        calls.append(q)
        return trusted(self, q, v)

    monkeypatch.setattr(cls, "update_trusted", counting)
    plain = run_episode(task, ctrl, seed=1, duration=0.3)
    assert len(calls) == 300 and len({id(q) for q in calls[-3:]}) == 3  # a new array every step
    calls.clear()
    hooked = run_episode(task, ctrl, seed=1, duration=0.3, hooks=[PassThrough()])  # the checked path
    assert not calls
    assert plain.metrics == hooked.metrics
    for key in plain.arrays:
        assert np.array_equal(plain.arrays[key], hooked.arrays[key]), key


@pytest.mark.parametrize("task_name", ["grasp_ball", "turn_cap"])
def test_reference_calls_equal_minimum_jerk(task_name):
    from compliant_hand.scenarios.demonstrator import minimum_jerk

    ref = make_task(task_name).reference
    times = np.concatenate([np.linspace(-1.0, ref.times[-1] + 1.0, 4001), ref.times, np.arange(3000) * 1e-3])
    for t in times:
        assert np.array_equal(ref(float(t)), minimum_jerk(ref.times, ref.poses, float(t))), t
    assert np.array_equal(ref(ref.times[1]), ref.poses[1])  # a key pose is reached exactly


def test_contact_arrays_kernel_gives_einsums_zero_signs():
    """A contact without force whose frame column is all negative: einsum's sum starts at +0."""
    from compliant_hand.sim import kernels

    frame = np.array([[-0.6, -0.8, -0.0, -0.8, -0.6, -0.0, -0.0, -0.0, -1.0]])  # rows: normal, t1, t2
    geom = np.array([[0, 1]], dtype=np.int32)
    address, dim = np.array([0], dtype=np.int32), np.array([3], dtype=np.int32)
    friction, pos = np.ones((1, 5)), np.zeros((1, 3))
    efc_force = np.zeros(4)
    geom_info = np.array([[0, 1], [1, 0], [0, -1], [0, 1]], dtype=np.int64)  # geom 0: hand, geom 1: object
    ints, vec, fn = np.empty((1, 4), dtype=np.int64), np.empty((3, 1, 3)), np.empty(1)
    for pyramidal in (1, 0):
        n = kernels.hand_contact_arrays(
            geom, address, dim, friction, frame, pos, efc_force, geom_info, pyramidal, ints, vec[0], vec[1],
            vec[2], fn,
        )  # fmt: skip
        assert n == 1
        expected = np.einsum("kji,kj->ki", frame.reshape(-1, 3, 3), np.zeros((1, 3)))
        assert vec[2].tobytes() == expected.tobytes()  # +0.0, not -0.0
