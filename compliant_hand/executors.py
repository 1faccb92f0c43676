"""Executors: where a campaign's jobs run — in this process, a local process pool, or a Ray cluster.

``serial`` (:class:`SerialExecutor`)
    in this process, one job after the other (tests, debugging, a debugger's breakpoints).
``process`` (:class:`ProcessExecutor`, the default)
    a local process pool, one worker per CPU (one worker or one job: in this process).
``ray`` (:class:`RayExecutor`, the ``distributed`` extra)
    the tasks of a Ray cluster, reached by address (``auto`` or ``HOST:PORT``); the files a
    job names are shipped by content hash (:mod:`compliant_hand.shipping`).

Every executor *returns* each job's result to the driver (this process); :func:`execute`
hands it to ``on_result`` as soon as it arrives, where campaigns write their result files
atomically, so the files (and resume) do not depend on which executor made them.
"""

from __future__ import annotations

import contextlib
import os
import socket
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from compliant_hand import __version__
from compliant_hand.exceptions import CompliantHandError, InvalidParameterError
from compliant_hand.shipping import _shipped_in, run_shipped

#: The executor names accepted by :func:`make_executor` (and ``--executor``).
EXECUTORS = ("serial", "process", "ray")
#: Default retries of a Ray task whose worker process died (node lost, OOM kill, crash).
RAY_MAX_RETRIES = 3
#: Seconds the Ray head's address may take to accept a TCP connection before we give up.
RAY_PROBE_TIMEOUT = 10.0


class ExecutorError(CompliantHandError):
    """An executor cannot be made or reached (unknown name, missing extra, unreachable Ray cluster)."""


def _with_note(exc: BaseException, failed: int, total: int) -> BaseException:
    if failed > 1 and hasattr(exc, "add_note"):
        exc.add_note(f"{failed} of {total} jobs failed; this is the first (the finished ones are saved)")
    return exc


class SerialExecutor:
    """Every job in this process, in order; a job's exception is raised at once."""

    name = "serial"
    slots = 1

    def imap(self, fn: Callable[[Any], Any], payload: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, fn(job))`` for every job."""
        for i, job in enumerate(payload):
            yield i, fn(job)

    def describe(self) -> str:
        """One line for logs."""
        return "serial (in this process)"


class ProcessExecutor:
    """A local process pool of ``workers`` processes (default: the CPU count).

    One worker, or a single job, runs in this process (as :class:`SerialExecutor`). A
    failing job does not stop the others: they finish, their results are handed back, and
    the first failure is raised at the end. ``fn`` must be a module-level function.
    """

    name = "process"

    def __init__(self, workers: int | None = None):
        if workers is not None and not (isinstance(workers, int) and workers >= 1):
            raise InvalidParameterError(f"workers must be an integer >= 1, got {workers!r}")
        self.workers = workers
        self.slots = workers or os.cpu_count() or 1

    def imap(self, fn: Callable[[Any], Any], payload: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, result)`` as jobs complete."""
        workers = self.workers or max(1, min(len(payload), os.cpu_count() or 1))
        if workers == 1 or len(payload) <= 1:
            yield from SerialExecutor().imap(fn, payload)
            return
        first: BaseException | None = None
        failed = 0
        pool = ProcessPoolExecutor(max_workers=workers)
        try:
            index = {pool.submit(fn, job): i for i, job in enumerate(payload)}
            pending = set(index)
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    exc = fut.exception()
                    if exc is not None:
                        failed += 1
                        first = first or exc
                        continue
                    yield index[fut], fut.result()
        finally:  # also when the consumer stops early (an error while saving, Ctrl-C)
            pool.shutdown(wait=True, cancel_futures=True)
        if first is not None:
            raise _with_note(first, failed, len(payload))

    def describe(self) -> str:
        """One line for logs."""
        return f"process pool ({self.workers or os.cpu_count()} workers)"


def _ray():
    try:
        import ray
    except ImportError:
        raise ExecutorError(
            "--executor ray needs the 'distributed' extra (ray is not installed): "
            "pip install 'compliant_hand[distributed]'"
        ) from None
    return ray


def _split_address(address: str) -> tuple[str, int]:
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ExecutorError(f"Ray address must be 'auto' or HOST:PORT, got {address!r}")
    return host.strip("[]"), int(port)


class RayExecutor:
    """The tasks of a Ray cluster (``ray start --head`` on one machine, ``ray start --address`` on others).

    Args:
        address: ``"auto"`` (the cluster ``ray start`` started on this machine, or
            ``$RAY_ADDRESS``) or ``"HOST:PORT"`` of the head node (GCS port, 6379 by default).
        max_retries: how often Ray reruns a task whose worker process died (a lost node, an
            out-of-memory kill); a job that still fails is reported at the end, the others
            are saved, and a rerun of the campaign resumes it.
        num_cpus: CPUs reserved per job (one episode is single-threaded).
        probe_timeout: seconds for the head's address to accept a TCP connection; an
            unreachable address is refused within this time, naming it.

    The driver (this process) keeps the connection only while :meth:`imap` runs, unless
    Ray was already initialised by the caller (then that connection is used and kept).
    """

    name = "ray"

    def __init__(
        self,
        address: str = "auto",
        *,
        max_retries: int = RAY_MAX_RETRIES,
        num_cpus: float = 1.0,
        probe_timeout: float = RAY_PROBE_TIMEOUT,
    ):
        if not isinstance(address, str) or not address:
            raise ExecutorError(f"Ray address must be 'auto' or HOST:PORT, got {address!r}")
        if address != "auto":
            _split_address(address)
        if not (isinstance(max_retries, int) and max_retries >= 0):
            raise InvalidParameterError(f"max_retries must be an integer >= 0, got {max_retries!r}")
        self.address = address
        self.max_retries = max_retries
        self.num_cpus = float(num_cpus)
        self.probe_timeout = float(probe_timeout)
        self.slots = 1

    def describe(self) -> str:
        """One line for logs."""
        return f"Ray cluster at {self.address}"

    def _resolve(self) -> str | None:
        """HOST:PORT to probe (None: ``auto`` with nothing to resolve, left to Ray)."""
        if self.address != "auto":
            return self.address
        env = os.environ.get("RAY_ADDRESS")
        if env and env != "auto" and "://" not in env:
            return env
        try:  # the address file `ray start` leaves for "auto" (Ray's own lookup)
            from ray._private.services import canonicalize_bootstrap_address

            return canonicalize_bootstrap_address("auto")
        except Exception:  # no running cluster, or Ray moved the helper
            return None

    def _probe(self, target: str) -> None:
        host, port = _split_address(target)
        try:
            with socket.create_connection((host, port), timeout=self.probe_timeout):
                pass
        except OSError as exc:
            raise ExecutorError(
                f"cannot reach the Ray cluster at {self.address}"
                + (f" ({target})" if target != self.address else "")
                + f": {exc.strerror or exc}; start one with `ray start --head` and pass its HOST:PORT"
            ) from None

    def connect(self) -> bool:
        """Connect this process to the cluster; return whether it connected (False: already was)."""
        ray = _ray()
        if ray.is_initialized():
            return False
        target = self._resolve()
        if target is None:
            raise ExecutorError(
                f"no Ray cluster found for address {self.address!r}: none was started on this machine "
                "(ray start --head) and RAY_ADDRESS is not set; pass --ray-address HOST:PORT"
            )
        self._probe(target)
        try:
            ray.init(
                address=target if self.address != "auto" else "auto",
                log_to_driver=False,
                configure_logging=False,
            )
        except Exception as exc:  # auth, version mismatch, ...: one clear line
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise ExecutorError(f"cannot connect to the Ray cluster at {self.address}: {first}") from None
        with contextlib.suppress(Exception):
            self.slots = max(1, int(ray.cluster_resources().get("CPU", 1) // max(self.num_cpus, 1e-9)))
        return True

    def imap(self, fn: Callable[[Any], Any], payload: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, result)`` as the cluster's tasks complete (a worker of another version refuses)."""
        if not payload:
            return
        ray = _ray()
        connected_here = self.connect()
        refs: list[Any] = []
        try:
            remote = ray.remote(num_cpus=self.num_cpus, max_retries=self.max_retries)(run_shipped)
            blobs: dict[str, Any] = {}
            for job in payload:
                needed: dict[str, Any] = {}
                for shipped in _shipped_in(job):
                    for rel, sha in shipped.files:
                        if sha not in blobs:
                            blobs[sha] = ray.put(shipped.read(rel))
                        needed[sha] = blobs[sha]
                refs.append(remote.remote(fn, job, needed, __version__))
            index = {ref: i for i, ref in enumerate(refs)}
            pending = list(refs)
            first: BaseException | None = None
            failed = 0
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                for ref in ready:
                    try:
                        result = ray.get(ref)
                    except ray.exceptions.RayTaskError as exc:  # the job raised: its own exception
                        failed += 1
                        first = first or (exc.cause if isinstance(exc.cause, BaseException) else exc)
                        continue
                    except ray.exceptions.RayError as exc:  # its worker died max_retries + 1 times
                        failed += 1
                        first = first or ExecutorError(
                            f"a job failed on the Ray cluster at {self.address} after "
                            f"{self.max_retries} retries: {str(exc).strip().splitlines()[0]}; "
                            "rerun the campaign to resume it"
                        )
                        continue
                    yield index[ref], result
            refs = []
            if first is not None:
                raise _with_note(first, failed, len(payload))
        finally:
            for ref in refs:  # stopped early: do not leave the cluster running our jobs
                with contextlib.suppress(Exception):
                    ray.cancel(ref)
            if connected_here:
                ray.shutdown()


Executor = SerialExecutor | ProcessExecutor | RayExecutor


def make_executor(
    kind: str | Executor | None = None, *, workers: int | None = None, ray_address: str | None = None
) -> Executor:
    """The executor ``kind`` (``serial``, ``process`` (default) or ``ray``), or ``kind`` itself.

    ``workers`` sizes the process pool; ``ray_address`` (``auto`` or ``HOST:PORT``) is the
    Ray cluster and needs ``kind="ray"``.
    """
    if isinstance(kind, (SerialExecutor, ProcessExecutor, RayExecutor)):
        return kind
    kind = "process" if kind is None else kind
    if kind not in EXECUTORS:
        raise ExecutorError(f"unknown executor {kind!r}; valid: {', '.join(EXECUTORS)}")
    if ray_address is not None and kind != "ray":
        raise ExecutorError(f"a Ray address ({ray_address}) needs the ray executor, not {kind!r}")
    if kind == "serial":
        return SerialExecutor()
    if kind == "process":
        return ProcessExecutor(workers)
    _ray()  # a clear error now if the extra is missing
    return RayExecutor(ray_address or "auto")


def execute(
    fn: Callable[[Any], Any],
    payload: Sequence[Any],
    *,
    workers: int | None = None,
    progress: bool = True,
    what: str = "episodes",
    done: int = 0,
    executor: str | Executor | None = None,
    ray_address: str | None = None,
    on_result: Callable[[Any, Any], None] | None = None,
    unit: str = "ep",
) -> list[Any]:
    """Call ``fn(job)`` for every job on ``executor`` (see :func:`make_executor`); return the results.

    ``fn`` must be a module-level function (it is pickled). ``on_result(job, result)`` runs
    here, in the driver, as each result arrives (in completion order): campaigns write
    their result files there, atomically. A job's exception is re-raised here (after the
    other jobs' results were handed to ``on_result``, except on the serial executor, which
    stops at once). The progress bar counts ``what`` over the whole campaign (``done``
    finished before this call), shows how many are running and the rate in ``unit`` per
    second (of this call's jobs; never inverted to seconds per ``unit``).
    """
    from tqdm import tqdm

    ex = make_executor(executor, workers=workers, ray_address=ray_address)
    results: list[Any] = []
    total = done + len(payload)
    fmt = "{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}, {rate_noinv_fmt}{postfix}]"
    with tqdm(total=total, initial=done, disable=not progress, desc=what, unit=unit, bar_format=fmt) as bar:
        if payload:
            bar.set_postfix_str(f"{min(ex.slots, len(payload))} running")
        for i, result in ex.imap(fn, payload):
            if on_result is not None:
                on_result(payload[i], result)
            results.append(result)
            bar.update(1)
            bar.set_postfix_str(f"{min(ex.slots, len(payload) - len(results))} running")
    return results
