"""Input checks shared by the hand model and its users."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from compliant_hand.exceptions import InvalidStateError

_ND, _F64, _frombuffer = np.ndarray, np.dtype(np.float64), np.frombuffer


def check_vector(value: npt.ArrayLike, size: int, name: str) -> np.ndarray:
    """Return ``value`` as a finite float64 vector of length ``size`` or raise ``InvalidStateError``.

    Args:
        value: array-like to validate.
        size: expected length.
        name: name used in the error message (e.g. ``"q"``).

    Returns:
        A new float64 array of shape ``(size,)``.
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (size,):
        arr = value.copy()  # fast path: one copy and one finiteness test
        if math.isfinite(float(arr @ arr)):
            return arr
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidStateError(f"{name} must be a numeric array of size {size}: {exc}") from None
    if arr.shape != (size,):
        raise InvalidStateError(f"{name} must have shape ({size},), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        bad = np.flatnonzero(~np.isfinite(arr)).tolist()
        raise InvalidStateError(f"{name} has non-finite entries at indices {bad} (expected size {size})")
    return arr


def check_state(q: npt.ArrayLike, v: npt.ArrayLike, size: int) -> tuple[np.ndarray, np.ndarray]:
    """``(check_vector(q, size, "q"), check_vector(v, size, "v"))``, read-only, with one finiteness test.

    The fast path (two float64 ``(size,)`` arrays) copies both into one immutable buffer
    (``np.frombuffer`` of their bytes: read-only, and no one can make it writable) and tests
    the sum of squares of all ``2·size`` entries (a dot product that overflows takes the full
    checks). Errors are those of :func:`check_vector`; the arrays returned are read-only.
    """
    if (
        type(q) is _ND
        and type(v) is _ND
        and q.dtype is _F64
        and v.dtype is _F64
        and q.shape == v.shape == (size,)
    ):
        both = _frombuffer(q.tobytes() + v.tobytes())
        if math.isfinite(both.dot(both)):
            return both[:size], both[size:]
    q, v = check_vector(q, size, "q"), check_vector(v, size, "v")
    q.setflags(write=False)
    v.setflags(write=False)
    return q, v
