"""The job grid every campaign shares: resume by run key, the files a job ships, one task per worker.

A campaign (``compare``, ``faults``, the gain sweep) is a list of independent jobs, each one
episode. :func:`split_done` separates the jobs whose result file already exists *and*
carries the current run key (:func:`~compliant_hand.results.run_key`) from those to run, so
a killed campaign resumes without redoing work and an edited scenario or controller config
is never answered with a stale result. The rest run on an executor
(:func:`compliant_hand.executors.execute`: serial, process pool or Ray), which hands every
result back to the driver; the driver writes the result files atomically.

A job carries the files it needs as :class:`~compliant_hand.shipping.Shipped` bundles
(:func:`ship_scenario`, :func:`ship_controller_config`, :func:`ship_weights`), so a Ray
worker runs exactly the content the driver's run key was made from; :func:`cached_task`
compiles a shipped scenario once per worker process.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

from compliant_hand.results import stored_run_key
from compliant_hand.shipping import Shipped, ship_files

J = TypeVar("J")

_TASKS: dict[tuple[str, str], Any] = {}


def ship_scenario(name: str) -> Shipped:
    """The scenario file of task ``name`` (registered name or YAML path) and its scene MJCF."""
    from compliant_hand.scenarios import load_scenario

    spec = load_scenario(name)
    root = spec.path.parent.resolve()
    rels = [spec.path.name, spec.scene_path.resolve().relative_to(root).as_posix()]
    try:  # files the scene itself names (meshes, includes) that live beside it
        import mujoco

        for dep in mujoco.mju_getXMLDependencies(str(spec.scene_path)):
            dep_path = Path(dep).resolve()
            if root in dep_path.parents and dep_path.relative_to(root).as_posix() not in rels:
                rels.append(dep_path.relative_to(root).as_posix())
    except Exception:  # older MuJoCo, or an MJCF it cannot parse alone: ship the two files
        pass
    return ship_files(root, rels)


def ship_controller_config(name: str) -> Shipped:
    """The campaign config file ``tasks/controllers/NAME.yaml`` of a controller."""
    from compliant_hand.assets import tasks_dir
    from compliant_hand.controllers.registry import controller_config

    controller_config(name)  # UnknownNameError listing the configs
    return ship_files(tasks_dir() / "controllers", [f"{name}.yaml"])


def load_controller_config(shipped: Shipped) -> dict:
    """A shipped controller config (:func:`ship_controller_config`), read like ``controller_config``."""
    from compliant_hand.controllers.registry import controller_config

    entry = shipped.path()
    return controller_config(entry.stem, entry.parent)


def ship_weights(path: str | Path) -> Shipped:
    """A TeachNet ``.safetensors`` checkpoint and its ``.json`` sidecar."""
    path = Path(path)
    return ship_files(path.parent, [path.name, path.with_suffix(".json").name])


def cached_task(name: str | Shipped, coupling: str = "none"):
    """The compiled task for this worker process (compiled once, reset per episode).

    ``name`` is a registered task name, a scenario YAML path, or a :class:`Shipped`
    scenario (:func:`ship_scenario`), which is keyed by its content hash.
    """
    key = (name.digest if isinstance(name, Shipped) else name, coupling)
    if key not in _TASKS:
        from compliant_hand.scenarios import make_task

        source = str(name.path()) if isinstance(name, Shipped) else name
        _TASKS[key] = make_task(source, coupling=coupling)
    return _TASKS[key]


def split_done(
    jobs: Sequence[J], path_of: Callable[[J], Path], key_of: Callable[[J], str]
) -> tuple[list[J], list[J]]:
    """``(todo, done)``: a job is done when its result file holds the run key ``key_of(job)``."""
    todo: list[J] = []
    done: list[J] = []
    for job in jobs:
        (done if stored_run_key(path_of(job)) == key_of(job) else todo).append(job)
    return todo, done
