"""Helpers the command modules share: the parser, argument types, extras, episodes, signals.

Every bad argument is refused while the command line is parsed, before anything runs,
with one line ``error: ...`` and exit code 2 (:class:`Parser`); the argument types here
(:func:`positive_int`, :func:`out_dir`, :func:`task_arg`, ...) say what was wrong. This
module imports the standard library only: the heavy modules come with the commands.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from compliant_hand.exceptions import CompliantHandError

#: extra name -> the modules it installs (checked before a command that needs it runs).
EXTRAS = {
    "vision": ("torch", "safetensors"),
    "viz": ("meshcat", "matplotlib"),
    "camera": ("pyrealsense2",),
    "distributed": ("ray",),
    "gym": ("gymnasium",),
    "export": ("h5py", "pyarrow"),
}

#: The hands of ``--hand``.
HANDS = ("shadow", "allegro")


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends with its default, unless the text already says it.

    No ``(default: None)`` or ``(default: False)``: an option without a value to show
    says in its help what happens when it is not given.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        no_value = action.default is None or action.default is False or action.default == argparse.SUPPRESS
        if "default" in text or no_value or action.required:  # (0 == False: compare by identity)
            return text
        if not action.option_strings and action.nargs in (None, 1):
            return text
        return text + " (default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line: ``error: ...`` (exit code 2)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # type: ignore[override]  # noqa: D102 - argparse's hook
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


# ---------------------------------------------------------------------------- argument types
def _number(kind: Callable[[str], float], low: float, what: str) -> Callable[[str], float]:
    def parse(value: str):
        try:
            number = kind(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {value!r}") from None
        if not number >= low or number != number or number in (float("inf"), float("-inf")):
            raise argparse.ArgumentTypeError(f"expected {what}, got {value!r}")
        return number

    parse.__name__ = what.replace(" ", "_")
    return parse


def positive_int(value: str) -> int:
    """An integer >= 1 (trials, workers, epochs, ...)."""
    return int(_number(int, 1, "a positive integer")(value))


def at_least(low: int, what: str) -> Callable[[str], int]:
    """An integer >= ``low``; the error says ``what`` the bound is."""
    return _number(int, low, f"an integer >= {low} ({what})")  # type: ignore[return-value]


def positive_float(value: str) -> float:
    """A finite number > 0 (durations [s], rates [Hz])."""
    number = _number(float, 0.0, "a positive number")(value)
    if number <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {value!r}")
    return number


def _creatable(path: Path, value: str) -> None:
    """Refuse a path below a file or in a folder this user cannot write."""
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"{value}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{value}: cannot write in {parent}")


def out_dir(value: str) -> str:
    """An output folder: an existing folder, or one that can be created (never a file)."""
    path = Path(value).expanduser()
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{value} is a file, not a folder")
    if not path.exists():
        _creatable(path, value)
    elif not os.access(path, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"cannot write in {value}")
    return value


def out_file(value: str) -> str:
    """An output file: not a folder, in a folder that exists or can be created."""
    path = Path(value).expanduser()
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{value} is a folder; name the file to write")
    _creatable(path, value)
    return value


def in_file(value: str) -> str:
    """An input file that exists."""
    path = Path(value).expanduser()
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{value} is a folder, not a file")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{value}: no such file")
    return value


def csv(value: str) -> list[str]:
    """``"a, b,,c"`` -> ``["a", "b", "c"]``."""
    return [v.strip() for v in value.split(",") if v.strip()]


def _as_type_error(fn: Callable[[], str]) -> str:
    try:
        return fn()
    except CompliantHandError as exc:  # UnknownNameError is a KeyError: argparse would not catch it
        raise argparse.ArgumentTypeError(str(exc)) from None


def task_arg(value: str) -> str:
    """One task: a registered name or a scenario ``.yaml`` file -> the name results are filed under."""
    from compliant_hand.scenarios import task_key

    if not value.strip():
        raise argparse.ArgumentTypeError("no task given")
    return _as_type_error(lambda: task_key(value.strip()))


def tasks_arg(value: str) -> list[str]:
    """A comma list of task names or scenario files, or ``all`` (the registered tasks)."""
    from compliant_hand.scenarios import ALL_TASKS

    if value.strip() == "all":
        return list(ALL_TASKS)
    names = [task_arg(v) for v in csv(value)]
    if not names:
        raise argparse.ArgumentTypeError("no tasks given (a comma list of tasks, or 'all')")
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"a task is named twice in {value!r}")
    return names


def campaign_controllers() -> list[str]:
    """The controllers a campaign can run: the files ``tasks/controllers/NAME.yaml``."""
    from compliant_hand.assets import tasks_dir

    return sorted(p.stem for p in (tasks_dir() / "controllers").glob("*.yaml"))


def controller_arg(value: str) -> str:
    """One controller name (``adaptive``, ``fixed``, ``position``)."""
    known = campaign_controllers()
    if value not in known:
        raise argparse.ArgumentTypeError(f"unknown controller {value!r}; valid: {', '.join(known)}")
    return value


def controllers_arg(value: str) -> list[str]:
    """A comma list of controller names."""
    names = [controller_arg(v) for v in csv(value)]
    if not names:
        raise argparse.ArgumentTypeError("no controllers given (a comma list, e.g. adaptive,fixed)")
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"a controller is named twice in {value!r}")
    return names


def hand_arg(value: str) -> str:
    """``shadow`` or ``allegro``."""
    if value not in HANDS:
        raise argparse.ArgumentTypeError(f"unknown hand {value!r}; valid: {', '.join(HANDS)}")
    return value


def add_workers(p: argparse.ArgumentParser) -> None:
    """``--workers`` (default: the CPU count)."""
    p.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        metavar="N",
        help="worker processes (default: the CPU count)",
    )


# ---------------------------------------------------------------------------- extras, files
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


def has_module(name: str) -> bool:
    """Whether ``import name`` works (without keeping an error around)."""
    try:
        importlib.import_module(name)
    except ImportError:
        return False
    return True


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


#: What an episode file holds (EpisodeLog.save): the arrays a replay needs.
EPISODE_ARRAYS = ("t", "q", "q_des", "stiffness", "damping", "feedforward")


def load_episode(path: str | Path, what: str = "episode", needs: Sequence[str] = EPISODE_ARRAYS):
    """The :class:`~compliant_hand.results.EpisodeLog` in ``path``, or a one-line error saying why not."""
    from compliant_hand.results import EpisodeLog

    path = Path(path)
    hint = "an episode .npz: the episode.npz of teleop or a campaign's episodes/.../seed_S.npz"
    if not path.is_file():
        raise CompliantHandError(f"{what} file {path} does not exist ({hint})")
    try:
        log = EpisodeLog.load(path)
    except CompliantHandError:
        raise
    except (KeyError, ValueError, TypeError):
        raise CompliantHandError(
            f"{path} is an .npz but not an episode (no episode header); {what}: {hint}"
        ) from None
    missing = [k for k in needs if k not in log.arrays]
    if missing:
        raise CompliantHandError(f"{path} is not a complete episode: no {', '.join(missing)} array")
    if len(log.arrays["t"]) == 0:
        raise CompliantHandError(f"{path}: the episode has no samples")
    return log


# ---------------------------------------------------------------------------- signals
class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that ``finally`` blocks and ``atexit`` run."""


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` (a KeyboardInterrupt).

    Python's default for SIGTERM ends the process at once, skipping the clean-up that
    stops the viewer server; this lets the command end the way Ctrl-C ends it.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
