"""The Gymnasium environments: registration, the env checker, the campaign loop reproduced, bad actions."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="the gym extra is not installed")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from compliant_hand.envs import ENV_IDS  # noqa: E402
from compliant_hand.exceptions import InvalidParameterError, InvalidStateError  # noqa: E402
from compliant_hand.scenarios import ALL_TASKS  # noqa: E402


def test_every_registered_task_has_an_env():
    assert set(ENV_IDS) == set(ALL_TASKS)
    assert ENV_IDS["grasp_ball"] == "compliant_hand/grasp_ball-v0"
    assert all(env_id in gym.registry for env_id in ENV_IDS.values())


@pytest.mark.parametrize("task", ALL_TASKS)
def test_check_env_passes(task):
    env = gym.make(ENV_IDS[task])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the checker's advice on unbounded / unnormalised Boxes
        check_env(env.unwrapped)
    u = env.unwrapped
    assert u.action_space.shape == (u.nv,)
    assert set(u.observation_space.spaces) == {"q", "v", "object_pose", "contact_force"}
    env.close()


def test_the_env_reproduces_the_campaign_episode():
    """Scripted targets fed at 1 kHz give the campaign's own metrics; the return is the task metric."""
    from compliant_hand.controllers.registry import controller_config, from_config
    from compliant_hand.rollout import run_episode
    from compliant_hand.scenarios import make_task
    from compliant_hand.targets import ScriptedSource

    task = make_task("touch_mouse")
    log = run_episode(task, from_config("fixed", task.hand, controller_config("fixed")), seed=0)

    env = gym.make(ENV_IDS["touch_mouse"], controller="fixed", action_hz=1000).unwrapped
    env.reset(seed=0)
    source = ScriptedSource(env.task, 0)
    source.reset()
    target, total, k = env.task.q0.copy(), 0.0, 0
    while True:
        q = source(k * env.dt)
        target = target if q is None else q
        _, reward, terminated, truncated, info = env.step(target)
        total += reward
        k += 1
        if terminated or truncated:
            break
    assert k == round(env.task.spec.duration * 1000) and truncated and not terminated
    m = info["episode_metrics"]
    for name in (
        "tracking_rms",
        "max_contact_force",
        "min_contact_fraction",
        "contact_dispersion",
        "success",
    ):
        assert m[name] == pytest.approx(log.metrics[name], rel=1e-12, abs=1e-12), name
    assert info["success"] == bool(log.metrics["success"])
    assert total == pytest.approx(info["task_metric"]) and info["task_metric"] == m[env.task_metric_name]
    assert info["stiffness"].shape == info["tau"].shape == (env.nv,)


def test_impedance_actions_scale_the_gains():
    env_j = gym.make(ENV_IDS["touch_mouse"], controller="fixed").unwrapped
    env_i = gym.make(ENV_IDS["touch_mouse"], controller="fixed", action="impedance").unwrapped
    nv = env_j.nv
    assert env_i.action_space.shape == (3 * nv,)
    obs_j, _ = env_j.reset(seed=0)
    obs_i, _ = env_i.reset(seed=0)
    q0 = env_j.task.q0
    for _ in range(3):  # unit scaling: the very same torques and states
        obs_j, _, _, _, info_j = env_j.step(q0)
        obs_i, _, _, _, info_i = env_i.step(np.concatenate([q0, np.zeros(2 * nv)]))
        assert np.array_equal(obs_j["q"], obs_i["q"]) and np.array_equal(info_j["tau"], info_i["tau"])
    _, _, _, _, info = env_i.step(np.concatenate([q0, np.full(nv, 2.0), np.full(nv, -1.0)]))
    assert np.allclose(info["stiffness"], 4.0 * env_i.controller.stiffness)
    assert np.allclose(info["damping"], 0.5 * env_i.controller.damping)
    assert (np.abs(info["tau"]) <= env_i.controller.effort_limit + 1e-12).all()


def test_bad_actions_raise_like_the_controller():
    env = gym.make(ENV_IDS["touch_mouse"]).unwrapped
    with pytest.raises(InvalidStateError, match="reset"):
        env.step(env.task.q0)
    env.reset(seed=0)
    with pytest.raises(InvalidStateError, match=r"shape \(24,\), got \(23,\)"):
        env.step(np.zeros(23))
    bad = env.task.q0.copy()
    bad[3] = np.nan
    with pytest.raises(InvalidStateError, match="non-finite"):
        env.step(bad)
    with pytest.raises(InvalidStateError):
        env.step("open")
    with pytest.raises(InvalidParameterError, match="divide"):
        gym.make(ENV_IDS["touch_mouse"], action_hz=33)
    with pytest.raises(InvalidParameterError, match="action mode"):
        gym.make(ENV_IDS["touch_mouse"], action="torque")


def test_sync_vector_env_of_two():
    envs = gym.vector.SyncVectorEnv([lambda: gym.make(ENV_IDS["touch_mouse"]) for _ in range(2)])
    obs, _ = envs.reset(seed=[0, 1])
    nv = envs.single_action_space.shape[0]
    assert obs["q"].shape == (2, nv) and obs["contact_force"].shape == (2, 5)
    envs.action_space.seed(0)
    for _ in range(3):
        obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
    assert reward.shape == (2,) and info["stiffness"].shape == (2, nv)
    envs.close()
