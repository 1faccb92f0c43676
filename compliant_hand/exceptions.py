"""Exceptions raised by compliant_hand.

Every error derives from :class:`CompliantHandError`, and each message names what was
wrong and what would have been accepted.
"""

from __future__ import annotations

from collections.abc import Sequence


class CompliantHandError(Exception):
    """Base class of every error raised by compliant_hand."""


class ModelLoadError(CompliantHandError):
    """A robot description (URDF, MJCF) is missing or malformed; the message names the file."""


class JointMapError(CompliantHandError):
    """The joint names of two models disagree; the message lists both sides."""

    def __init__(
        self, left_name: str, left: Sequence[str], right_name: str, right: Sequence[str], detail: str
    ):
        self.left = list(left)
        self.right = list(right)
        width = max([len(n) for n in self.left] + [len(left_name), 4])
        rows = [f"  {left_name:<{width}}  {right_name}"]
        for i in range(max(len(self.left), len(self.right))):
            a = self.left[i] if i < len(self.left) else "-"
            b = self.right[i] if i < len(self.right) else "-"
            mark = "" if a == b else "   <-- differs"
            rows.append(f"  {a:<{width}}  {b}{mark}")
        super().__init__(f"joint map mismatch: {detail}\n" + "\n".join(rows))


class InvalidStateError(CompliantHandError, ValueError):
    """A joint state or target has the wrong size, dtype or non-finite entries."""


class InvalidParameterError(CompliantHandError, ValueError):
    """A constructor or configuration parameter is out of range; the message gives the allowed range."""


class UnknownNameError(CompliantHandError, KeyError):
    """A name (joint, frame, task, controller) is unknown; the message lists the valid names."""

    def __init__(self, kind: str, name: str, valid: Sequence[str]):
        self.kind, self.name, self.valid = kind, name, list(valid)
        super().__init__(f"unknown {kind} {name!r}; valid: {', '.join(self.valid)}")

    def __str__(self) -> str:  # KeyError would quote the whole message otherwise
        return str(self.args[0])
