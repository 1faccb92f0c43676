"""``--executor serial|process|ray`` and ``--ray-address``: where a campaign's episodes run.

For every campaign command (``compare``, ``run``, ``demo``, ``sweep``, ``faults``,
``teachnet dataset``)::

    add_executor_arguments(parser)          # when building the subparser
    ex = executor_from_args(args)           # when the command runs: pass executor=ex
"""

from __future__ import annotations

import argparse

from compliant_hand.executors import EXECUTORS, Executor, make_executor

EXECUTOR_HELP = (
    "where the episodes run: serial (this process; tests, debugging), process (a local "
    "process pool, the default) or ray (a Ray cluster, the 'distributed' extra)"
)
RAY_ADDRESS_HELP = (
    "the Ray cluster for --executor ray: 'auto' (the one `ray start` started on this "
    "machine, or $RAY_ADDRESS; the default) or HEAD_HOST:PORT (6379 unless changed)"
)


def add_executor_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--executor`` (default ``process``) and ``--ray-address`` to ``parser``."""
    parser.add_argument("--executor", choices=EXECUTORS, default="process", help=EXECUTOR_HELP)
    parser.add_argument("--ray-address", default=None, metavar="auto|HOST:PORT", help=RAY_ADDRESS_HELP)


def executor_from_args(args: argparse.Namespace) -> Executor:
    """The executor the parsed ``--executor`` / ``--ray-address`` (and ``--workers``) ask for.

    Raises:
        ExecutorError: ``--ray-address`` without ``--executor ray``, a malformed address,
            or ``--executor ray`` without the ``distributed`` extra (one line each).
    """
    return make_executor(
        getattr(args, "executor", None) or "process",
        workers=getattr(args, "workers", None),
        ray_address=getattr(args, "ray_address", None),
    )
