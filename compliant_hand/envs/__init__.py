"""Gymnasium environments: one per registered task, ``compliant_hand/<task>-v0``.

Importing this package registers every task of :data:`~compliant_hand.scenarios.ALL_TASKS`
(needs the ``gym`` extra, ``pip install 'compliant_hand[gym]'``)::

    import gymnasium as gym
    import compliant_hand.envs  # registers compliant_hand/grasp_ball-v0, ...

    env = gym.make("compliant_hand/grasp_ball-v0", controller="fixed", action="impedance", action_hz=50)
    obs, info = env.reset(seed=0)

or, without the import, ``gym.make("compliant_hand.envs:compliant_hand/grasp_ball-v0")``.
The environment class, its spaces, reward and episode end are documented in
:class:`~compliant_hand.envs.env.HandTaskEnv`; the reward's progress metrics in
:mod:`compliant_hand.envs.progress` (which needs no Gymnasium).
"""

from __future__ import annotations

from typing import Any

from compliant_hand.scenarios import ALL_TASKS

#: task name -> its environment id.
ENV_IDS: dict[str, str] = {name: f"compliant_hand/{name}-v0" for name in ALL_TASKS}


def register_envs() -> list[str]:
    """Register ``compliant_hand/<task>-v0`` for every registered task (idempotent); return the ids."""
    import gymnasium

    for name, env_id in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id, entry_point="compliant_hand.envs.env:HandTaskEnv", kwargs={"task": name}
            )
    return list(ENV_IDS.values())


try:
    import gymnasium as _gymnasium  # noqa: F401
except ImportError:  # the gym extra is missing: compliant_hand.envs.progress still works
    pass
else:
    register_envs()


def __getattr__(name: str) -> Any:
    if name == "HandTaskEnv":
        try:
            from compliant_hand.envs.env import HandTaskEnv
        except ImportError as exc:
            from compliant_hand.exceptions import CompliantHandError

            raise CompliantHandError(
                f"the Gymnasium environments need the 'gym' extra ({exc}): pip install 'compliant_hand[gym]'"
            ) from None
        return HandTaskEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["ENV_IDS", "HandTaskEnv", "register_envs"]
