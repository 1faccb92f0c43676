"""The command line describes itself: version, help for every option with its default, a light start."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from compliant_hand import __version__
from compliant_hand.cli import build_parser, main
from compliant_hand.cli import tasks as cli_tasks
from compliant_hand.cli import vision as cli_vision
from compliant_hand.cli import viz as cli_viz

#: Modules that ``import compliant_hand`` + building the parser must not load.
HEAVY = ("torch", "meshcat", "matplotlib", "mujoco", "pinocchio", "safetensors", "tornado", "zmq")


def _parsers(parser: argparse.ArgumentParser, prefix: str = "compliant-hand"):
    """Every (command path, parser), the root included."""
    yield prefix, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, f"{prefix} {name}")


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"compliant_hand {__version__}"


def test_every_option_has_help_and_shows_its_default(capsys):
    missing, no_default = [], []
    for path, parser in _parsers(build_parser()):
        for action in parser._actions:
            if isinstance(
                action, (argparse._HelpAction, argparse._VersionAction, argparse._SubParsersAction)
            ):
                continue
            name = "/".join(action.option_strings) or action.dest
            if not (action.help or "").strip():
                missing.append(f"{path} {name}")
            takes_value = action.nargs != 0
            if action.option_strings and takes_value and not action.required:
                parser.format_help()  # the formatter must accept every help string
                text = parser._get_formatter()._expand_help(action)
                if "default" not in text:
                    no_default.append(f"{path} {name}")
    assert not missing, f"options without help: {missing}"
    assert not no_default, f"options whose help does not show the default: {no_default}"


def test_help_of_every_command_renders(capsys):
    for path, _ in _parsers(build_parser()):
        argv = path.split()[1:] + ["--help"]
        assert main(argv) == 0, argv
        out = capsys.readouterr().out
        assert out.startswith("usage: " + path)
    assert main(["run", "--help"]) == 0
    out = capsys.readouterr().out
    assert "scenario .yaml file" in out and "(default: 1)" in out and "(default: out/run)" in out
    assert main(["teleop", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert (
        "'teachnet' = the demonstrator's hand RENDERED" in out
        and "'teachnet-camera' = a real RealSense" in out
    )
    assert "episode length [s]" in out


def test_every_command_is_listed(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for command in (
        "info",
        "tasks",
        "run",
        "compare",
        "demo",
        "sweep",
        "faults",
        "teachnet",
        "teleop",
        "replay",
    ):
        assert f"    {command}" in out, command


def test_names_kept_in_the_cli_match_the_package():
    from compliant_hand.campaigns.compare import CAMPAIGN_SOURCES
    from compliant_hand.targets import SOURCES
    from compliant_hand.vision.dataset import SPLITS
    from compliant_hand.viz.colors import QUANTITIES

    assert cli_viz.SOURCES == tuple(SOURCES)
    assert cli_viz.QUANTITIES == tuple(QUANTITIES)
    assert cli_tasks.CAMPAIGN_SOURCES == tuple(CAMPAIGN_SOURCES)
    assert cli_vision.SPLITS == tuple(SPLITS)


def test_batch_kept_in_the_cli_matches_training():
    pytest.importorskip("torch")
    from compliant_hand.vision.train import BATCH

    assert cli_vision.BATCH == BATCH


def test_import_and_parser_leave_heavy_modules_out():
    code = (
        "import sys, json\n"
        "import compliant_hand, compliant_hand.cli\n"
        "compliant_hand.cli.build_parser()\n"
        f"print(json.dumps(sorted(m for m in {list(HEAVY)!r} if m in sys.modules)))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert json.loads(res.stdout) == []


def test_lazy_names_still_import():
    import compliant_hand

    assert compliant_hand.HandModel.__name__ == "HandModel"
    assert compliant_hand.make_controller.__name__ == "make_controller"
    assert issubclass(compliant_hand.UnknownNameError, compliant_hand.CompliantHandError)
    assert set(compliant_hand.__all__) <= set(dir(compliant_hand))
    with pytest.raises(AttributeError):
        compliant_hand.nope  # noqa: B018
