"""Input checks shared by the hand model and its users."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from compliant_hand.exceptions import InvalidStateError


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
