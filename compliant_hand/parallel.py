"""Run independent jobs in a process pool with a progress bar (``compare``, ``faults``)."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any


def run_jobs(
    fn: Callable[[Any], Any],
    payload: Sequence[Any],
    *,
    workers: int | None = None,
    progress: bool = True,
    desc: str = "running",
    unit: str = "job",
) -> list[Any]:
    """Call ``fn(job)`` for every job, in ``workers`` processes (default: CPU count).

    ``fn`` must be a module-level function (it is pickled). One worker, or a single job,
    runs in this process. A job's exception is re-raised here. Results come back in
    completion order.
    """
    from tqdm import tqdm

    workers = workers or max(1, min(len(payload), os.cpu_count() or 1))
    results = []
    with tqdm(total=len(payload), disable=not progress, desc=desc, unit=unit) as bar:
        if workers == 1 or len(payload) <= 1:
            for job in payload:
                results.append(fn(job))
                bar.update(1)
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                for fut in as_completed([pool.submit(fn, job) for job in payload]):
                    results.append(fut.result())
                    bar.update(1)
    return results
