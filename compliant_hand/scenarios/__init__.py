"""Task scenarios: one registry of the YAML files in the top-level ``tasks/`` folder."""

from __future__ import annotations

from pathlib import Path

from compliant_hand import assets
from compliant_hand.exceptions import UnknownNameError
from compliant_hand.scenarios.scenario import ScenarioError, ScenarioSpec, load_scenario_file

#: The registered tasks, in the seed's order.
ALL_TASKS: tuple[str, ...] = (
    "grasp_cube",
    "grasp_cylinder",
    "grasp_can",
    "grasp_ball",
    "open_door",
    "turn_cap",
    "touch_mouse",
)


def scenario_path(name: str) -> Path:
    """File of a registered task (a path to a user's own YAML file also works)."""
    candidate = Path(name)
    if candidate.suffix in (".yaml", ".yml") and candidate.is_file():
        return candidate
    if name not in ALL_TASKS:
        raise UnknownNameError("task", name, ALL_TASKS)
    return assets.tasks_dir() / f"{name}.yaml"


def load_scenario(name: str) -> ScenarioSpec:
    """Load a registered task by name, or any scenario YAML file by path."""
    return load_scenario_file(scenario_path(name))


def make_task(name: str, *, coupling: str = "none"):
    """Compile a scenario into a runnable :class:`~compliant_hand.scenarios.task.Task`."""
    from compliant_hand.scenarios.task import Task

    return Task(load_scenario(name), coupling=coupling)


__all__ = [
    "ALL_TASKS",
    "ScenarioError",
    "ScenarioSpec",
    "load_scenario",
    "load_scenario_file",
    "make_task",
    "scenario_path",
]
