"""Optional extras explain themselves: a command whose extra is missing is listed and says what to install.

A missing module is simulated with ``sys.modules[name] = None`` (then ``import name``
raises ImportError), in this process or, where the whole import graph matters, in a
subprocess started that way.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from compliant_hand.cli import main

TESTSET = Path(__file__).parent / "data" / "teachnet_testset.npz"


@pytest.fixture(scope="module")
def episode(tmp_path_factory) -> Path:
    """A tiny fake episode file (enough for the checks before a replay starts)."""
    import numpy as np

    from compliant_hand.results import EpisodeLog

    path = tmp_path_factory.mktemp("extras") / "episode.npz"
    arrays = {k: np.zeros((3, 24)) for k in ("q", "q_des", "stiffness", "damping", "feedforward")}
    EpisodeLog({"t": np.arange(3) * 0.01, **arrays}, {"task": {"name": "turn_cap"}}).save(path)
    return path


def _says_install(capsys, argv, extra: str) -> None:
    assert main(argv) == 2, argv
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert f"pip install 'compliant_hand[{extra}]'" in err[0], err


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "turn_cap", "--source", "teachnet", "--out", "{tmp}/o"],
        ["compare", "--tasks", "turn_cap", "--source", "teachnet", "--out", "{tmp}/o"],
        ["teleop", "--task", "turn_cap", "--source", "teachnet", "--out", "{tmp}/o"],
        ["teleop", "--task", "turn_cap", "--source", "teachnet-camera", "--out", "{tmp}/o"],
        ["teachnet", "dataset", "--pairs", "10", "--out", "{tmp}/o"],
        ["teachnet", "eval", "--data", str(TESTSET), "--json", "{tmp}/e.json"],
    ],
    ids=lambda a: " ".join(a[:4]),
)
def test_without_torch(monkeypatch, capsys, tmp_path, argv):
    monkeypatch.setitem(sys.modules, "torch", None)
    _says_install(capsys, [a.format(tmp=tmp_path) for a in argv], "vision")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "argv", [["teleop", "--task", "turn_cap", "--viz"], ["replay"], ["replay", "--html"]], ids=" ".join
)
def test_without_meshcat(monkeypatch, capsys, tmp_path, episode, argv):
    monkeypatch.setitem(sys.modules, "meshcat", None)
    if argv[0] == "teleop":
        argv = [*argv, "--out", str(tmp_path / "o")]
    else:
        argv = ["replay", str(episode), *(["--html", str(tmp_path / "r.html")] if "--html" in argv else [])]
    _says_install(capsys, argv, "viz")
    assert list(tmp_path.iterdir()) == []


def _python(code: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=timeout
    )


def test_every_command_listed_without_any_extra():
    res = _python(
        """
        import sys
        for name in ("torch", "safetensors", "meshcat", "matplotlib", "pyrealsense2"):
            sys.modules[name] = None
        from compliant_hand.cli import main
        sys.exit(main(["--help"]))
        """
    )
    assert res.returncode == 0, res.stderr
    for command in ("run", "compare", "faults", "teachnet", "teleop", "replay"):
        assert f"    {command}" in res.stdout


def test_headless_teleop_needs_neither_meshcat_nor_matplotlib(tmp_path):
    res = _python(
        f"""
        import sys
        sys.modules["meshcat"] = None
        sys.modules["matplotlib"] = None
        from compliant_hand.cli import main
        sys.exit(main(["teleop", "--task", "turn_cap", "--duration", "0.1", "--out", {str(tmp_path)!r}]))
        """
    )
    assert res.returncode == 0, res.stderr
    assert "gains figure skipped" in res.stdout and "pip install 'compliant_hand[viz]'" in res.stdout
    assert (tmp_path / "episode.npz").is_file() and not (tmp_path / "episode_gains.png").exists()
    assert "Traceback" not in res.stderr
