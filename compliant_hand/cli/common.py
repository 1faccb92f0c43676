"""Helpers the command modules share: list arguments, optional extras, the hand by name."""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from compliant_hand.exceptions import CompliantHandError

#: extra name -> the modules it installs (checked before a command that needs it runs).
EXTRAS = {"vision": ("torch", "safetensors"), "viz": ("meshcat", "matplotlib"), "camera": ("pyrealsense2",)}


def csv(value: str) -> list[str]:
    """``"a, b,,c"`` -> ``["a", "b", "c"]``."""
    return [v.strip() for v in value.split(",") if v.strip()]


def tasks_arg(value: str) -> list[str]:
    """A comma list of task names or scenario files, or ``all`` (the registered tasks)."""
    from compliant_hand.scenarios import ALL_TASKS

    return list(ALL_TASKS) if value == "all" else csv(value)


def require_extra(extra: str, what: str) -> None:
    """Raise a one-line error naming ``pip install 'compliant_hand[EXTRA]'`` if it is missing."""
    for module in EXTRAS[extra]:
        try:
            importlib.import_module(module)
        except ImportError:
            raise CompliantHandError(
                f"{what} needs the {extra!r} extra ({module} is not installed): "
                f"pip install 'compliant_hand[{extra}]'"
            ) from None


def load_hand(name: str):
    """The hand ``shadow`` or ``allegro``; loader warnings are printed on stderr."""
    from compliant_hand.hand_model import HandModel

    loaders = {"shadow": HandModel.shadow_hand, "allegro": HandModel.allegro_hand}
    if name not in loaders:
        raise CompliantHandError(f"unknown hand {name!r}; valid: {', '.join(loaders)}")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        hand = loaders[name]()
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    return hand


def add_workers(p: argparse.ArgumentParser) -> None:
    """``--workers`` (default: the CPU count)."""
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
