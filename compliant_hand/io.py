"""Atomic file writes: temp file in the same folder, fsync, rename.

A reader (or a resumed run) sees either the old file or the complete new one, never a
truncated one, even if the writer is killed mid-write.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from compliant_hand.exceptions import CompliantHandError


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    try:  # make the rename itself durable
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError:  # pragma: no cover - some filesystems refuse directory fsync
        pass
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 text atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | Path, obj: Any) -> Path:
    """Write JSON (indented, keys sorted) atomically."""
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True, default=_json_default) + "\n")


def atomic_save_npz(path: str | Path, compress: bool = True, **arrays: np.ndarray) -> Path:
    """``np.savez(_compressed)`` to ``path`` atomically (no pickled objects allowed)."""
    buffer = io.BytesIO()
    # numpy's stubs cannot tell array keywords from allow_pickle: hence the ignore
    (np.savez_compressed if compress else np.savez)(buffer, **arrays)  # type: ignore[arg-type]
    return atomic_write_bytes(path, buffer.getvalue())


class DataFileError(CompliantHandError, ValueError):
    """A data file (``.npz``) is missing, truncated or not what it should be; the message names it."""


_ZIP_MAGIC = b"PK\x03\x04"
_NPY_MAGIC = b"\x93NUMPY"


def load_npz(path: str | Path) -> dict[str, np.ndarray]:
    """Load an ``.npz`` written by :func:`atomic_save_npz` (``allow_pickle=False``).

    Raises:
        DataFileError: the file is missing, is a folder, is not an ``.npz`` archive (text,
            ``.npy``, empty), is truncated, or holds object arrays (refused, never unpickled).
    """
    path = Path(path)
    try:
        with open(path, "rb") as handle:
            magic = handle.read(len(_NPY_MAGIC))
    except FileNotFoundError:
        raise DataFileError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise DataFileError(f"{path} is a folder, not an .npz file") from None
    except OSError as exc:
        raise DataFileError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not magic:
        raise DataFileError(f"{path} is empty, not an .npz archive")
    if magic.startswith(_NPY_MAGIC):
        raise DataFileError(f"{path} is a single .npy array, not an .npz archive")
    if not magic.startswith(_ZIP_MAGIC):
        raise DataFileError(f"{path} is not an .npz archive (it does not start like a zip file)")
    try:
        with np.load(path, allow_pickle=False) as archive:
            return {k: archive[k] for k in archive.files}
    except (zipfile.BadZipFile, EOFError, zlib.error) as exc:
        raise DataFileError(f"{path} is truncated or corrupt ({exc})") from None
    except ValueError as exc:
        if "allow_pickle" in str(exc):
            raise DataFileError(
                f"{path} holds object arrays, which are refused (no pickle is loaded)"
            ) from None
        raise DataFileError(f"{path} is corrupt: {exc}") from None
    except OSError as exc:
        raise DataFileError(f"{path}: cannot read: {exc}") from None


def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
