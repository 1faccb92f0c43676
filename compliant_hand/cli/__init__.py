"""``compliant-hand`` command line.

Each command module (``tasks``, ``faults``, ``vision``, ``viz``) is plain argparse and
adds its subcommands with ``register(subparsers)``; heavy or optional dependencies are
imported only when a command runs, so every command is always listed, ``--help`` and
``compliant-hand tasks`` start in a fraction of a second, and a command whose extra is
missing says which ``pip install 'compliant_hand[...]'`` it needs. A command module that
fails to import is an error, never a silently hidden command.

Bad input is refused before anything runs, in one line ``error: ...`` with exit code 2:
the argument types of :mod:`compliant_hand.cli.common` check values while the command
line is parsed, and a :class:`~compliant_hand.exceptions.CompliantHandError` a command
raises is printed the same way.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from compliant_hand.cli.common import HANDS, Parser, Terminated, hand_arg
from compliant_hand.exceptions import CompliantHandError

#: The command modules, in help order.
COMMAND_MODULES: tuple[str, ...] = (
    "compliant_hand.cli.tasks",
    "compliant_hand.cli.faults",
    "compliant_hand.cli.vision",
    "compliant_hand.cli.viz",
    "compliant_hand.cli.export",
    "compliant_hand.cli.render",
)


def _cmd_info(args: argparse.Namespace) -> int:
    from compliant_hand.cli.common import load_hand

    print(load_hand(args.hand).describe())
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand (imports the standard library only)."""
    from compliant_hand import __version__

    parser = Parser(prog="compliant-hand", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"compliant_hand {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("info", help="print the loaded hand: DoF, joint names and limits")
    p.add_argument("--hand", type=hand_arg, default="shadow", help=f"the hand: {' or '.join(HANDS)}")
    p.set_defaults(func=_cmd_info)
    for module_name in COMMAND_MODULES:
        importlib.import_module(module_name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``compliant-hand``: the exit code (2: bad input, 130: interrupted)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a usage error (already printed)
        return exc.code if isinstance(exc.code, int) else 0 if exc.code is None else 2
    try:
        return int(args.func(args) or 0)
    except CompliantHandError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print("terminated" if isinstance(exc, Terminated) else "interrupted", file=sys.stderr)
        return 143 if isinstance(exc, Terminated) else 130
