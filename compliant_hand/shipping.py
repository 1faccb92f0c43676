"""Shipping files by content: what a job needs, named by SHA-256, readable on any worker.

A job names the files it needs (a scenario YAML and its scene, a controller config,
TeachNet weights) as a :class:`Shipped` bundle: relative paths and the SHA-256 of each
file, read on the driver. In the driver's process, and with the serial and process
executors, the files are opened where they are after a hash check (a file edited while a
campaign runs is refused). On a Ray worker (:mod:`compliant_hand.executors`) each file's
bytes arrive through the object store and are written into a cache folder named by the
bundle's hash (:func:`cache_dir`) before the job runs (:func:`run_shipped`), so a worker on
another machine needs only the installed package and runs exactly the driver's content.
"""

from __future__ import annotations

import hashlib
import os
import socket
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from compliant_hand.exceptions import CompliantHandError, InvalidParameterError
from compliant_hand.io import atomic_write_bytes


@dataclass(frozen=True)
class Shipped:
    """Files one job needs, named by content: ``(relative path, sha256)`` pairs under ``root``.

    ``root`` is the folder the files were read from on the driver; the first file is the
    bundle's entry (what :meth:`path` returns). Make one with :func:`ship_files` (or the
    campaign helpers of :mod:`compliant_hand.campaigns.grid`).
    """

    files: tuple[tuple[str, str], ...]
    root: str

    @property
    def digest(self) -> str:
        """SHA-256 (16 hex digits) over the relative paths and their hashes."""
        text = "\n".join(f"{rel} {sha}" for rel, sha in self.files)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def read(self, rel: str) -> bytes:
        """The driver-side bytes of one file (checked against its hash)."""
        sha = dict(self.files)[rel]
        data = (Path(self.root) / rel).read_bytes()
        if hashlib.sha256(data).hexdigest() != sha:
            raise CompliantHandError(
                f"{Path(self.root) / rel} changed while the campaign ran (its hash is no longer {sha[:16]}); "
                "rerun the campaign"
            )
        return data

    def path(self) -> Path:
        """Where the entry file is readable in this process (materialised first on a Ray worker)."""
        return _materialise(self)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def ship_files(root: str | Path, rels: Sequence[str | Path]) -> Shipped:
    """A :class:`Shipped` bundle of files ``rels`` (relative to ``root``; the first is the entry)."""
    root = Path(root).resolve()
    files = []
    for rel in rels:
        rel = Path(rel).as_posix()
        if rel.startswith("/") or ".." in Path(rel).parts:
            raise InvalidParameterError(f"shipped file {rel!r} must be relative to {root}, inside it")
        files.append((rel, _sha256(root / rel)))
    return Shipped(tuple(files), str(root))


def cache_dir() -> Path:
    """Where a Ray worker keeps shipped files: ``$COMPLIANT_HAND_CACHE`` or the temp folder."""
    base = os.environ.get("COMPLIANT_HAND_CACHE")
    if base:
        return Path(base)
    uid = os.getuid() if hasattr(os, "getuid") else 0
    return Path(tempfile.gettempdir()) / f"compliant_hand-{uid}" / "shipped"


#: Set while a shipped job runs on a Ray worker: sha256 -> object ref (or bytes) of the file.
_BLOBS: dict[str, Any] | None = None
_VERIFIED: set[tuple[Path, str]] = set()


def _materialise(shipped: Shipped) -> Path:
    if _BLOBS is None:  # driver, serial or process executor: the files are where they were read
        for rel, sha in shipped.files:
            path = Path(shipped.root) / rel
            if (path, sha) not in _VERIFIED:
                if not path.is_file() or _sha256(path) != sha:
                    raise CompliantHandError(
                        f"{path} changed while the campaign ran (its hash is no longer {sha[:16]}); "
                        "rerun the campaign"
                    )
                _VERIFIED.add((path, sha))
        return Path(shipped.root) / shipped.files[0][0]
    folder = cache_dir() / shipped.digest
    for rel, sha in shipped.files:
        path = folder / rel
        if (path, sha) in _VERIFIED:
            continue
        if not (path.is_file() and _sha256(path) == sha):
            if sha not in _BLOBS:
                raise CompliantHandError(f"shipped file {rel} ({sha[:16]}) was not sent with the job")
            data = _BLOBS[sha]
            if not isinstance(data, bytes):  # an object ref: fetch it from the object store
                import ray

                data = ray.get(data)
            if hashlib.sha256(data).hexdigest() != sha:
                raise CompliantHandError(f"shipped file {rel} arrived corrupted (hash mismatch)")
            atomic_write_bytes(path, data)
        _VERIFIED.add((path, sha))
    return folder / shipped.files[0][0]


def _shipped_in(job: Any) -> Iterator[Shipped]:
    """Every :class:`Shipped` inside a job (tuples, lists and dict values, recursively)."""
    if isinstance(job, Shipped):
        yield job
    elif isinstance(job, (tuple, list)):
        for item in job:
            yield from _shipped_in(item)
    elif isinstance(job, dict):
        for item in job.values():
            yield from _shipped_in(item)


def run_shipped(fn: Callable[[Any], Any], job: Any, blobs: dict[str, Any], version: str | None = None) -> Any:
    """Run ``fn(job)`` with the shipped files of ``blobs`` (sha256 -> bytes or object ref).

    This is what a Ray worker runs; ``blobs`` may also hold plain bytes (tests). With
    ``version`` (the driver's), a worker with another compliant_hand version refuses the job.
    """
    global _BLOBS
    if version is not None:
        from compliant_hand import __version__

        if version != __version__:
            raise CompliantHandError(
                f"this Ray worker ({socket.gethostname()}) has compliant_hand {__version__}, the driver "
                f"{version}: install the same version on every node"
            )
    previous, _BLOBS = _BLOBS, blobs
    try:
        return fn(job)
    finally:
        _BLOBS = previous
