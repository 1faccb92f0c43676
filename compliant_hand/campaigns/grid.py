"""The job grid every campaign shares: jobs, resume by run key, the executor, one task per worker.

A campaign (``compare``, ``faults``, the gain sweep) is a list of independent jobs, each
one episode. :func:`split_done` separates the jobs whose result file already exists *and*
carries the current run key (:func:`~compliant_hand.results.run_key`) from those to run,
so a killed campaign resumes without redoing work and an edited scenario or controller
config is never answered with a stale result. :func:`execute` runs the rest in a process
pool (or in this process for one worker) with a progress bar; each job writes its own
result file atomically, so a kill leaves no partial file.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, TypeVar

from compliant_hand.results import stored_run_key

J = TypeVar("J")

_TASKS: dict[tuple[str, str], Any] = {}


def cached_task(name: str, coupling: str = "none"):
    """The compiled task ``name`` for this worker process (compiled once, reset per episode)."""
    key = (name, coupling)
    if key not in _TASKS:
        from compliant_hand.scenarios import make_task

        _TASKS[key] = make_task(name, coupling=coupling)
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


def execute(
    fn: Callable[[Any], Any],
    payload: Sequence[Any],
    *,
    workers: int | None = None,
    progress: bool = True,
    what: str = "episodes",
    done: int = 0,
) -> list[Any]:
    """Call ``fn(job)`` for every job, in ``workers`` processes (default: CPU count).

    ``fn`` must be a module-level function (it is pickled). One worker, or a single job,
    runs in this process. A job's exception is re-raised here. Results come back in
    completion order. The progress bar counts ``what`` over the whole campaign
    (``done`` finished before this call) and shows how many are running.
    """
    from tqdm import tqdm

    workers = workers or max(1, min(len(payload), os.cpu_count() or 1))
    results: list[Any] = []
    total = done + len(payload)
    with tqdm(total=total, initial=done, disable=not progress, desc=what, unit="ep") as bar:
        if workers == 1 or len(payload) <= 1:
            for job in payload:
                bar.set_postfix_str("1 running")
                results.append(fn(job))
                bar.update(1)
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = [pool.submit(fn, job) for job in payload]
                for fut in as_completed(futures):
                    results.append(fut.result())
                    bar.update(1)
                    running = min(workers, len(payload) - len(results))
                    bar.set_postfix_str(f"{running} running")
    return results
