"""Helpers the fault modules share (private)."""

from __future__ import annotations

from compliant_hand.exceptions import InvalidParameterError


def check(cond: bool, message: str) -> None:
    """Raise :class:`InvalidParameterError` with ``message`` unless ``cond`` holds."""
    if not cond:
        raise InvalidParameterError(message)
