"""Task scenarios: one registry of the YAML files in the top-level ``tasks/`` folder.

Wherever a task is asked for, a registered name (:data:`ALL_TASKS`) or the path of a
scenario YAML file works; a file's ``scene:`` is resolved next to it. The campaigns
name their result folders by task (``episodes/TASK/...``), so a scenario file is first
given a name with :func:`task_key`: the ``name:`` written in the file. That name then
works like a registered one in this process and in every worker process it starts (the
name -> file table travels in the environment variable :data:`SCENARIO_FILES_ENV`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from compliant_hand import assets
from compliant_hand.exceptions import InvalidParameterError, UnknownNameError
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

#: JSON ``{name: absolute path}`` of the scenario files named by :func:`task_key`.
SCENARIO_FILES_ENV = "COMPLIANT_HAND_SCENARIO_FILES"

SUFFIXES = (".yaml", ".yml")


def scenario_files() -> dict[str, str]:
    """The scenario files given a name in this process (or its parent): name -> path."""
    try:
        table = json.loads(os.environ.get(SCENARIO_FILES_ENV) or "{}")
    except json.JSONDecodeError:
        return {}
    return {str(k): str(v) for k, v in table.items()} if isinstance(table, dict) else {}


def is_scenario_file(name: str | Path) -> bool:
    """Whether ``name`` is meant as a file (a ``.yaml``/``.yml`` suffix or a path separator)."""
    text = str(name)
    return Path(text).suffix in SUFFIXES or "/" in text or os.sep in text


def scenario_path(name: str | Path) -> Path:
    """File of a registered task, of a name given by :func:`task_key`, or a scenario file path.

    Raises:
        InvalidParameterError: ``name`` is a path and no such file exists.
        UnknownNameError: ``name`` is neither a path nor a known name.
    """
    text = str(name)
    if is_scenario_file(text):
        path = Path(text).expanduser()
        if not path.is_file():
            raise InvalidParameterError(f"scenario file {text} does not exist")
        return path
    if text in ALL_TASKS:
        return assets.tasks_dir() / f"{text}.yaml"
    files = scenario_files()
    if text in files:
        return Path(files[text])
    raise UnknownNameError("task", text, [*ALL_TASKS, "or a scenario .yaml file"])


def task_key(name: str | Path) -> str:
    """The name the campaigns file a task under: a registered name as is, a file by its ``name:``.

    A scenario file is loaded (so a malformed one is refused here, naming the key) and its
    name is recorded for :func:`scenario_path`, here and in worker processes started later.

    Raises:
        InvalidParameterError: the file's name is a registered task (another file) or was
            already given to another file.
    """
    if not is_scenario_file(name):
        scenario_path(name)  # UnknownNameError for an unknown name
        return str(name)
    path = scenario_path(name).resolve()
    spec = load_scenario_file(path)
    key = spec.name
    if key in ALL_TASKS:
        if path == (assets.tasks_dir() / f"{key}.yaml").resolve():
            return key
        raise InvalidParameterError(
            f"{name}: its name {key!r} is a registered task; give the copy its own name (name: my_{key})"
        )
    files = scenario_files()
    if files.get(key, str(path)) != str(path):
        raise InvalidParameterError(f"{name}: the name {key!r} is already the name of {files[key]}")
    files[key] = str(path)
    os.environ[SCENARIO_FILES_ENV] = json.dumps(files)
    return key


def load_scenario(name: str | Path) -> ScenarioSpec:
    """Load a registered task by name, or any scenario YAML file by path."""
    return load_scenario_file(scenario_path(name))


def make_task(name: str | Path, *, coupling: str = "none"):
    """Compile a scenario into a runnable :class:`~compliant_hand.scenarios.task.Task`."""
    from compliant_hand.scenarios.task import Task

    return Task(load_scenario(name), coupling=coupling)


__all__ = [
    "ALL_TASKS",
    "SCENARIO_FILES_ENV",
    "ScenarioError",
    "ScenarioSpec",
    "is_scenario_file",
    "load_scenario",
    "load_scenario_file",
    "make_task",
    "scenario_files",
    "scenario_path",
    "task_key",
]
