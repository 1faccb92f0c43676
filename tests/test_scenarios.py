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
    return dataclasses.replace(
        spec,
        duration=duration,
        keyframes=tuple(dataclasses.replace(k, t=k.t * s) for k in spec.keyframes),
        events=tuple(dataclasses.replace(e, t=e.t * s) for e in spec.events),
    )


class _Built:
    def __init__(self, name: str):
        self.task = Task(short_spec(name))
        d, m = self.task.sim.data, self.task.sim.model
        self.qpos0, self.qvel0 = d.qpos.copy(), d.qvel.copy()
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
    np.testing.assert_array_equal(task.sim.state().q, task.q0)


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


def test_top_level_not_a_mapping(scenario_copy):
    scenario_copy.write_text("- just\n- a list\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario_file(scenario_copy)
    assert scenario_copy.name in str(info.value)
    assert "duration" in str(info.value)  # the allowed keys
