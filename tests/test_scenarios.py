"""Every registered scenario × controller on a short horizon, scenario-file errors, log round trip."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from compliant_hand import assets
from compliant_hand.controllers.registry import make_controller
from compliant_hand.results import EpisodeLog
from compliant_hand.rollout import run_episode
from compliant_hand.scenarios import ALL_TASKS, ScenarioError, load_scenario, load_scenario_file
from compliant_hand.scenarios.task import Task

CONTROLLERS = ("adaptive", "fixed", "position")
HORIZON = 0.4  # [s]


def short_spec(name: str, duration: float = HORIZON):
    """The scenario with its whole timeline (keyframes, events) compressed into ``duration``.

    Compressing rather than cutting keeps the reaching and closing in the horizon, so the
    sweep sees contacts, saturation and the support removal, not a hand at rest.
    """
    spec = load_scenario(name)
    s = duration / spec.duration
    success = dict(spec.success)
    if "phase_start" in success:
        success["phase_start"] *= s
    return dataclasses.replace(
        spec,
        duration=duration,
        keyframes=tuple(dataclasses.replace(k, t=k.t * s) for k in spec.keyframes),
        events=tuple(dataclasses.replace(e, t=e.t * s, duration=e.duration * s) for e in spec.events),
        success=success,
    )


class _Built:
    def __init__(self, name: str):
        # the compressed timeline is faster than the real one: only the real one is checked
        # against the scenery (tests/test_task_audit.py)
        self.task = Task(short_spec(name), check_reference=False)
        d, m = self.task.sim.data, self.task.sim.model
        self.qpos0, self.qvel0 = d.qpos.copy(), d.qvel.copy()
        self.mocap0, self.eq0 = d.mocap_pos.copy(), d.eq_active.copy()
        self.contype0, self.conaffinity0 = m.geom_contype.copy(), m.geom_conaffinity.copy()


@pytest.fixture(scope="module")
def built():
    """``built(name)``: the short Task of a scenario and its state right after construction (cached)."""
    cache: dict[str, _Built] = {}

    def get(name: str) -> _Built:
        if name not in cache:
            cache[name] = _Built(name)
        return cache[name]

    return get


@pytest.mark.parametrize("controller_name", CONTROLLERS)
@pytest.mark.parametrize("scenario", ALL_TASKS)
def test_sweep(built, scenario, controller_name):
    b = built(scenario)
    task = b.task
    controller = make_controller(controller_name, task.hand)
    log1 = run_episode(task, controller, seed=7)
    log2 = run_episode(task, controller, seed=7)

    # same seed -> identical logs
    assert log1.arrays.keys() == log2.arrays.keys()
    for key in log1.arrays:
        assert np.array_equal(log1.arrays[key], log2.arrays[key]), f"{key} differs between identical runs"
    assert log1.meta == log2.meta
    assert log1.metrics == log2.metrics

    # metrics finite
    for key, value in log1.metrics.items():
        assert np.isfinite(value), f"metric {key} = {value}"
    assert log1.metrics["nonfinite_torques"] == 0.0
    assert log1.metrics["out_of_limit_torques"] == 0.0

    # torques within the effort limit at every logged step
    tau = log1.arrays["tau"]
    assert tau.shape == (int(round(HORIZON / task.sim.timestep / 10)), task.hand.nv)
    assert np.all(np.isfinite(tau))
    over = np.abs(tau) > task.hand.effort_limit + 1e-12
    assert not over.any(), f"|tau| above the limit at {np.argwhere(over)[:5].tolist()}"

    # reset restores the initial state of the whole MuJoCo model
    d, m = task.sim.data, task.sim.model
    moved = not (np.array_equal(d.qpos, b.qpos0) and np.array_equal(d.qvel, b.qvel0))
    assert moved, "the episode did not change the state: the reset check below would be vacuous"
    task.reset()
    np.testing.assert_array_equal(d.qpos, b.qpos0)
    np.testing.assert_array_equal(d.qvel, b.qvel0)
    assert d.time == 0.0
    np.testing.assert_array_equal(m.geom_contype, b.contype0)
    np.testing.assert_array_equal(m.geom_conaffinity, b.conaffinity0)
    np.testing.assert_array_equal(d.mocap_pos, b.mocap0)  # a lowered support is back up
    np.testing.assert_array_equal(d.eq_active, b.eq0)  # a broken seal is whole again
    assert task.broken_seals == {}
    np.testing.assert_array_equal(task.sim.state().q, task.q0)

    # every contact row says which finger and whether it touches an object or the scenery
    a = log1.arrays
    n = a["contact_t"].size
    assert a["contact_region"].shape == a["contact_on_object"].shape == (n,)
    names = log1.meta["body_names"]
    for other, on_object in zip(a["contact_other"], a["contact_on_object"], strict=True):
        assert (names[other] in log1.meta["object_bodies"]) == bool(on_object)
    for key in ("object_force_max", "object_force_mean", "scenery_force_max"):
        assert key in log1.metrics


def test_different_seed_changes_the_log(built):
    task = built("grasp_ball").task
    controller = make_controller("adaptive", task.hand)
    a = run_episode(task, controller, seed=1)
    b = run_episode(task, controller, seed=2)
    assert not np.array_equal(a.arrays["q_des"], b.arrays["q_des"])


def test_episode_log_round_trip(built, tmp_path):
    task = built("grasp_cube").task
    log = run_episode(task, make_controller("position", task.hand), seed=3)
    assert log.arrays["contact_t"].size > 0  # the round trip includes contact rows
    path = log.save(tmp_path / "episode.npz")
    loaded = EpisodeLog.load(path)
    assert loaded.arrays.keys() == log.arrays.keys()
    for key, value in log.arrays.items():
        assert loaded.arrays[key].dtype == value.dtype, key
        np.testing.assert_array_equal(loaded.arrays[key], value, err_msg=key)
    assert loaded.meta == log.meta
    assert loaded.metrics == log.metrics


# --------------------------------------------------------------------------- scenario-file errors
SOURCE = "grasp_ball"


@pytest.fixture()
def scenario_copy(tmp_path) -> Path:
    """A copy of a real scenario and its scene in ``tmp_path/task/``; returns the YAML path."""
    folder = tmp_path / "task"
    (folder / "scenes").mkdir(parents=True)
    src = assets.tasks_dir() / f"{SOURCE}.yaml"
    dst = folder / src.name
    shutil.copy(src, dst)
    shutil.copy(assets.tasks_dir() / "scenes" / f"{SOURCE}.xml", folder / "scenes" / f"{SOURCE}.xml")
    return dst


def _edit(path: Path, change) -> None:
    raw = yaml.safe_load(path.read_text())
    change(raw)
    path.write_text(yaml.safe_dump(raw, sort_keys=False))


def test_copy_is_valid(scenario_copy):
    spec = load_scenario_file(scenario_copy)
    assert spec.name == SOURCE


def _expect(path: Path, key: str, *also: str) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        load_scenario_file(path)
    message = str(info.value)
    assert path.name in message, message
    assert f"'{key}'" in message, message
    for part in also:
        assert part in message, message
    return info.value


def test_unknown_top_level_key(scenario_copy):
    _edit(scenario_copy, lambda r: r.update(colour="red"))
    err = _expect(scenario_copy, "colour", "unknown key", "allowed", "duration", "teleop", "success")
    assert err.key == "colour"


def test_unknown_nested_key(scenario_copy):
    _edit(scenario_copy, lambda r: r["teleop"].update(jitter=0.1))
    _expect(scenario_copy, "teleop.jitter", "unknown key", "bias_std", "latency", "noise_std", "rate_hz")


def test_unknown_keyframe_key(scenario_copy):
    _edit(scenario_copy, lambda r: r["demonstrator"]["keyframes"][1].update(speed=2.0))
    _expect(scenario_copy, "demonstrator.keyframes[1].speed", "joints", "relative_to", "tips")


def test_unknown_success_key(scenario_copy):
    _edit(scenario_copy, lambda r: r["success"].update(min_force=1.0))
    _expect(scenario_copy, "success.min_force", "max_slip", "min_hold_time")


def test_missing_required_key(scenario_copy):
    _edit(scenario_copy, lambda r: r.pop("duration"))
    _expect(scenario_copy, "duration", "missing")


def test_missing_nested_required_key(scenario_copy):
    _edit(scenario_copy, lambda r: r["hand"].pop("gravity"))
    _expect(scenario_copy, "hand.gravity", "missing")


def test_non_number_duration(scenario_copy):
    _edit(scenario_copy, lambda r: r.update(duration="long"))
    _expect(scenario_copy, "duration", "number", "'long'")


def test_non_number_nested(scenario_copy):
    _edit(scenario_copy, lambda r: r["teleop"].update(noise_std=[0.1]))
    _expect(scenario_copy, "teleop.noise_std", "number")


def test_boolean_is_not_a_number(scenario_copy):
    _edit(scenario_copy, lambda r: r["hand"].update(gravity=[0.0, True, 0.0]))
    _expect(scenario_copy, "hand.gravity[1]", "number")


def test_missing_object_body(scenario_copy):
    scene = scenario_copy.parent / "scenes" / f"{SOURCE}.xml"
    scene.write_text(scene.read_text().replace('name="ball"', 'name="sphere"'))
    spec = load_scenario_file(scenario_copy)  # the file itself is well formed
    with pytest.raises(ScenarioError) as info:
        Task(spec)
    message = str(info.value)
    assert scenario_copy.name in message
    assert "'objects'" in message
    assert "'ball'" in message and "sphere" in message  # what is missing and what is there


def test_scene_path_escaping_the_folder(scenario_copy):
    (scenario_copy.parent.parent / "x.xml").write_text("<mujoco/>")  # exists, but outside
    _edit(scenario_copy, lambda r: r.update(scene="../x.xml"))
    _expect(scenario_copy, "scene", "escapes", "../x.xml")


def test_scene_file_not_found(scenario_copy):
    _edit(scenario_copy, lambda r: r.update(scene="scenes/nothing.xml"))
    _expect(scenario_copy, "scene", "not found")


def test_invalid_yaml(scenario_copy):
    scenario_copy.write_text("name: grasp_ball\nobjects: [ball\nduration: 6.0\n")
    _expect(scenario_copy, "<file>", "invalid YAML")


def test_lower_support_needs_distance_and_duration(scenario_copy):
    _edit(scenario_copy, lambda r: r["events"][0].pop("distance"))
    _expect(scenario_copy, "events[0].distance", "missing", "lower_support")


def test_event_with_two_actions(scenario_copy):
    _edit(scenario_copy, lambda r: r["events"][0].update(remove_support="support"))
    _expect(scenario_copy, "events[0]", "exactly one of", "lower_support", "remove_support")


def test_unknown_seal_key(scenario_copy):
    _edit(scenario_copy, lambda r: r.update(seals=[{"equality": "x", "torque": 1.0}]))
    _expect(scenario_copy, "seals[0].torque", "unknown key", "breakaway_torque")


def test_seal_without_equality_in_the_scene(scenario_copy):
    _edit(scenario_copy, lambda r: r.update(seals=[{"equality": "lid_seal", "breakaway_torque": 0.1}]))
    with pytest.raises(ScenarioError) as info:
        Task(load_scenario_file(scenario_copy))
    assert "'seals[0].equality'" in str(info.value) and "lid_seal" in str(info.value)


def test_lowering_a_body_that_is_not_mocap(scenario_copy):
    scene = scenario_copy.parent / "scenes" / f"{SOURCE}.xml"
    scene.write_text(scene.read_text().replace(' mocap="true"', ""))
    with pytest.raises(ScenarioError) as info:
        Task(load_scenario_file(scenario_copy))
    assert "mocap" in str(info.value) and "'support'" in str(info.value)


def test_scenery_overlapping_the_hand_at_the_start_is_refused(scenario_copy):
    scene = scenario_copy.parent / "scenes" / f"{SOURCE}.xml"
    # a block of scenery right where the first finger rests at the initial pose
    block = '<body name="shelf" pos="0.033 -0.01 0.40"><geom type="box" size="0.01 0.01 0.01"/></body>'
    scene.write_text(scene.read_text().replace("</worldbody>", block + "</worldbody>"))
    with pytest.raises(ScenarioError) as info:
        Task(load_scenario_file(scenario_copy))
    message = str(info.value)
    assert scenario_copy.name in message and "'hand.initial_pose'" in message
    assert "task grasp_ball" in message and "overlaps" in message and "mm" in message


def test_unreachable_key_pose_is_refused_with_its_residual(scenario_copy):
    # the first finger's key pose 20 cm from the object: out of reach
    _edit(
        scenario_copy, lambda r: r["demonstrator"]["keyframes"][2]["tips"].update(rh_fftip=[0.0, -0.2, 0.0])
    )
    with pytest.raises(ScenarioError) as info:
        Task(load_scenario_file(scenario_copy))
    message = str(info.value)
    assert "task grasp_ball" in message and "rh_fftip" in message
    assert (
        "keyframes[t=1]" in message and "mm from its target" in message and "max_residual 2.0 mm" in message
    )


def test_reference_through_the_scenery_is_refused(scenario_copy):
    scene = scenario_copy.parent / "scenes" / f"{SOURCE}.xml"
    # a thin plate across the first finger's path to the object (clear of the start pose)
    plate = '<body name="plate" pos="0.03 -0.04 0.43"><geom type="box" size="0.012 0.003 0.012"/></body>'
    scene.write_text(scene.read_text().replace("</worldbody>", plate + "</worldbody>"))
    spec = load_scenario_file(scenario_copy)
    with pytest.raises(ScenarioError) as info:
        Task(dataclasses.replace(spec, max_residual=1.0))  # judge the path, not the key poses
    message = str(info.value)
    assert "task grasp_ball" in message and "the reference brings" in message and "plate" in message


def test_lower_support_moves_the_mocap_body_along_gravity():
    task = Task(load_scenario("grasp_cube"))
    event = task.spec.events[0]
    body = task.sim.model.body("support")
    mocap = int(task.sim.model.body_mocapid[body.id])
    p0 = task.sim.data.mocap_pos[mocap].copy()
    assert task.apply_events(event.t - 0.01) == []
    assert task.apply_events(event.t) == ["support"]
    np.testing.assert_allclose(task.sim.data.mocap_pos[mocap], p0, atol=1e-12)
    task.apply_events(event.t + event.duration / 2)  # minimum jerk: half way at half time
    np.testing.assert_allclose(task.sim.data.mocap_pos[mocap], p0 - [0, event.distance / 2, 0], atol=1e-12)
    task.apply_events(event.end + 1.0)
    np.testing.assert_allclose(task.sim.data.mocap_pos[mocap], p0 - [0, event.distance, 0], atol=1e-12)
    task.reset()
    np.testing.assert_allclose(task.sim.data.mocap_pos[mocap], p0, atol=1e-12)


def test_cap_seal_holds_below_its_breakaway_torque_and_breaks_above():
    import mujoco

    task = Task(load_scenario("turn_cap"))
    model, data = task.sim.model, task.sim.data
    dof = model.jnt_dofadr[model.joint("cap_hinge").id]
    breakaway = task.spec.seals[0].breakaway_torque

    def spin(torque: float, steps: int = 300) -> float:
        for _ in range(steps):
            task.apply_events(data.time)
            data.qfrc_applied[dof] = torque
            mujoco.mj_step(model, data)
        return task.joint_value("cap_hinge")

    task.reset()
    assert abs(spin(0.8 * breakaway)) < 1e-3 and task.broken_seals == {}
    assert abs(spin(1.5 * breakaway)) > 0.1  # broke, then turns against the running friction
    assert "cap_seal" in task.broken_seals
    data.qfrc_applied[:] = 0.0
    task.reset()
    assert task.broken_seals == {} and data.eq_active.all()


def test_top_level_not_a_mapping(scenario_copy):
    scenario_copy.write_text("- just\n- a list\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario_file(scenario_copy)
    assert scenario_copy.name in str(info.value)
    assert "duration" in str(info.value)  # the allowed keys
