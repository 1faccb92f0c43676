"""``compliant-hand`` command line.

Subcommands register themselves through small ``register(subparsers)`` functions, so
optional parts (vision, viz) add commands only when their module imports.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Callable, Sequence

from compliant_hand.exceptions import CompliantHandError

HANDS: dict[str, Callable] = {}


def _hand(name: str):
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


def _cmd_info(args: argparse.Namespace) -> int:
    hand = _hand(args.hand)
    print(hand.describe())
    return 0


def _register_info(sub) -> None:
    p = sub.add_parser("info", help="print the loaded hand: DoF, joint names and limits")
    p.add_argument("--hand", default="shadow", help="shadow (default) or allegro")
    p.set_defaults(func=_cmd_info)


# Modules that may add subcommands: (module, human-readable extra it needs).
PLUGINS: tuple[tuple[str, str], ...] = (
    ("compliant_hand.experiment_cli", ""),
    ("compliant_hand.faults_cli", ""),
    ("compliant_hand.vision.cli", "vision"),
    ("compliant_hand.viz.cli", "viz"),
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand."""
    parser = argparse.ArgumentParser(prog="compliant-hand", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    _register_info(sub)
    for module_name, _extra in PLUGINS:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith("compliant_hand"):
                continue  # that part of the project is not there yet
            continue  # an optional dependency is missing; its commands are hidden
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``compliant-hand``."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CompliantHandError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
