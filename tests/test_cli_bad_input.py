"""Every command refuses bad input before it works: one line ``error: ...``, exit code 2, at once.

Each case runs ``compliant_hand.cli.main`` in this process and checks the exit code, that
stderr is exactly one line starting with ``error:`` (no traceback), that it names the
problem, that it took well under the time any simulation would, and that nothing was
written. A few cases also run the real console command in a subprocess.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from compliant_hand.cli import main
from compliant_hand.results import EpisodeLog
from compliant_hand.scenarios import SCENARIO_FILES_ENV

FAST_S = 3.0  # a refusal takes far less; the smallest simulation takes more


@pytest.fixture(autouse=True)
def _own_scenario_table(monkeypatch):
    monkeypatch.setenv(SCENARIO_FILES_ENV, "{}")  # restored (unset) after each test


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    """A plain file, a small fake episode, its truncated copy, a text '.npz', a non-episode '.npz'."""
    d = tmp_path_factory.mktemp("bad_input")
    f = {"file": d / "a_file", "episode": d / "episode.npz", "truncated": d / "truncated.npz"}
    f["file"].write_text("not a folder\n")
    t = np.arange(5) * 0.01
    arrays = {k: np.zeros((5, 24)) for k in ("q", "q_des", "stiffness", "damping", "feedforward")}
    meta = {"task": {"name": "turn_cap"}, "joint_names": [f"j{i}" for i in range(24)]}
    EpisodeLog({"t": t, **arrays}, meta).save(f["episode"])
    f["truncated"].write_bytes(f["episode"].read_bytes()[:300])
    f["text"] = d / "text.npz"
    f["text"].write_text("hello, I am text\n")
    f["other"] = d / "other.npz"
    np.savez(f["other"], a=np.zeros(3))
    f["objects"] = d / "objects.npz"
    np.savez(f["objects"], a=np.array([{"x": 1}], dtype=object))
    f["dataset"] = d / "small_dataset"
    f["dataset"].mkdir()
    shards = {"0": {"split": "train", "frames": 20, "file": "shard_0.npz"}}
    (f["dataset"] / "manifest.json").write_text(json.dumps({"shards": shards}))
    return f


def _refused(capsys, argv: list[str], *needles: str) -> str:
    t0 = time.perf_counter()
    rc = main(argv)
    elapsed = time.perf_counter() - t0
    err = capsys.readouterr().err
    lines = err.strip("\n").splitlines()
    assert rc == 2, (argv, rc, err)
    assert len(lines) == 1, (argv, err)
    assert lines[0].startswith("error: "), err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert elapsed < FAST_S, f"{argv}: {elapsed:.1f} s: something ran before the refusal"
    return lines[0]


# ---------------------------------------------------------------------------- --out is a file
@pytest.mark.parametrize(
    "argv",
    [
        ["run", "turn_cap", "--out", "{file}"],
        ["compare", "--tasks", "turn_cap", "--out", "{file}"],
        ["faults", "--tasks", "turn_cap", "--out", "{file}"],
        ["teleop", "--task", "turn_cap", "--out", "{file}"],
        ["teleop", "--task", "turn_cap", "--out", "{file}/below"],
        ["demo", "--out", "{file}"],
        ["sweep", "--out", "{file}"],
        ["teachnet", "train", "--data", "x", "--out", "{file}"],
    ],
    ids=lambda a: " ".join(a[:2]),
)
def test_out_naming_a_file(capsys, files, argv):
    argv = [a.format(file=files["file"]) for a in argv]
    _refused(capsys, argv, "--out", "is a file, not a folder")


def test_replay_html_below_a_file_or_on_a_folder(capsys, files, tmp_path):
    _refused(
        capsys, ["replay", str(files["episode"]), "--html", f"{files['file']}/r.html"], "--html", "is a file"
    )
    _refused(capsys, ["replay", str(files["episode"]), "--html", str(tmp_path)], "--html", "is a folder")
    assert list(tmp_path.iterdir()) == []


def test_render_out_must_be_a_png_file(capsys, files, tmp_path):
    _refused(capsys, ["render", "grasp_cube", "--out", str(tmp_path / "sheet")], "--out", "name a .png file")
    _refused(capsys, ["render", "grasp_cube", "--out", str(tmp_path)], "--out", "is a folder")
    _refused(capsys, ["render", "grasp_cube", "--out", f"{files['file']}/s.png"], "--out", "is a file")
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------- counts and numbers
@pytest.mark.parametrize(
    "argv",
    [
        ["run", "turn_cap", "--trials", "0"],
        ["run", "turn_cap", "--trials", "-1"],
        ["compare", "--trials", "0"],
        ["faults", "--trials", "0"],
        ["demo", "--trials", "0"],
        ["sweep", "--trials", "0"],
        ["run", "turn_cap", "--workers", "0"],
        ["compare", "--workers", "-2"],
        ["faults", "--workers", "0"],
        ["teachnet", "dataset", "--pairs", "0", "--out", "x"],
        ["teachnet", "train", "--data", "x", "--out", "x", "--epochs", "0"],
    ],
    ids=" ".join,
)
def test_counts_must_be_positive(capsys, tmp_path, argv):
    _refused(
        capsys, [*argv, *(["--out", str(tmp_path / "o")] if "--out" not in argv else [])], "positive integer"
    )
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["replay", "{episode}", "--fps", "0"],
        ["replay", "{episode}", "--fps", "-5"],
        ["replay", "{episode}", "--fps", "nan"],
        ["teleop", "--task", "turn_cap", "--duration", "-1", "--out", "{tmp}"],
        ["teleop", "--task", "turn_cap", "--duration", "0", "--out", "{tmp}"],
    ],
    ids=" ".join,
)
def test_rates_and_durations_must_be_positive(capsys, files, tmp_path, argv):
    argv = [a.format(episode=files["episode"], tmp=tmp_path / "o") for a in argv]
    _refused(capsys, argv, "positive number")
    assert not (tmp_path / "o").exists()


def test_empty_task_and_controller_lists(capsys):
    _refused(capsys, ["compare", "--tasks", ""], "--tasks", "no tasks given")
    _refused(capsys, ["compare", "--tasks", " , "], "no tasks given")
    _refused(capsys, ["compare", "--controllers", ""], "--controllers", "no controllers given")
    _refused(capsys, ["faults", "--tasks", ""], "no tasks given")


def test_unknown_controller_names_the_valid_ones_only(capsys):
    line = _refused(capsys, ["compare", "--controllers", "adaptiv"], "unknown controller 'adaptiv'")
    assert "valid: adaptive, fixed, position" in line
    assert "/" not in line.split("valid:")[1].split("(see")[0]  # no file path
    _refused(capsys, ["run", "turn_cap", "--controller", "adaptiv"], "valid: adaptive, fixed, position")
    _refused(capsys, ["faults", "--controllers", "adaptive,nope"], "unknown controller 'nope'")


def test_unknown_task_and_missing_scenario_file(capsys, tmp_path):
    _refused(capsys, ["run", "nope"], "unknown task 'nope'", "scenario .yaml")
    missing = tmp_path / "my.yaml"
    _refused(capsys, ["run", str(missing)], f"scenario file {missing} does not exist")
    _refused(capsys, ["compare", "--tasks", f"turn_cap,{missing}"], "does not exist")
    _refused(capsys, ["teleop", "--task", str(missing), "--out", str(tmp_path)], "does not exist")


# ---------------------------------------------------------------------------- bad .npz files
BAD_NPZ = {
    "truncated": "truncated or corrupt",
    "text": "not an .npz archive",
    "other": "not an episode",
    "objects": "object arrays, which are refused",
}


@pytest.mark.parametrize("kind", list(BAD_NPZ))
@pytest.mark.parametrize("command", ["replay", "replay --html", "teleop --replay-file"])
def test_bad_episode_files(capsys, files, tmp_path, kind, command):
    pytest.importorskip("meshcat")
    path = str(files[kind])
    argv = {
        "replay": ["replay", path],
        "replay --html": ["replay", path, "--html", str(tmp_path / "r.html")],
        "teleop --replay-file": [
            "teleop",
            "--task",
            "turn_cap",
            "--source",
            "replay",
            "--replay-file",
            path,
            "--out",
            str(tmp_path / "o"),
        ],
    }[command]
    line = _refused(capsys, argv, path, BAD_NPZ[kind])
    assert "pickled" not in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kind", list(BAD_NPZ))
def test_bad_teachnet_test_sets(capsys, files, kind, tmp_path):
    expect = dict(BAD_NPZ, other="not a TeachNet test set: no human or joints array")
    out = tmp_path / "eval.json"
    line = _refused(
        capsys, ["teachnet", "eval", "--data", str(files[kind]), "--json", str(out)], expect[kind]
    )
    assert "pickled" not in line and not out.exists()


def test_teachnet_eval_split(capsys, files, tmp_path):
    testset = Path(__file__).parent / "data" / "teachnet_testset.npz"
    _refused(
        capsys, ["teachnet", "eval", "--data", str(testset), "--split", "bogus"], "invalid choice: 'bogus'"
    )
    _refused(capsys, ["teachnet", "eval", "--data", str(testset), "--split", "val"], "without splits")
    _refused(capsys, ["teachnet", "eval", "--data", str(tmp_path / "nothing")], "neither a dataset folder")


def test_teachnet_train_needs_one_batch(capsys, files, tmp_path):
    out = tmp_path / "run"
    _refused(
        capsys, ["teachnet", "train", "--data", "x", "--out", str(out), "--max-train", "10"], "integer >= 64"
    )
    _refused(
        capsys,
        ["teachnet", "train", "--data", str(files["dataset"]), "--out", str(out)],
        "20 training frames, fewer than one batch (64)",
    )
    _refused(capsys, ["teachnet", "train", "--data", str(tmp_path), "--out", str(out)], "no manifest.json")
    assert not out.exists()


def test_train_function_refuses_fewer_frames_than_a_batch(tmp_path):
    """``vision.train.train`` itself, on a real (tiny) dataset: no KeyError 'total'."""
    pytest.importorskip("torch")
    from compliant_hand.exceptions import InvalidParameterError
    from compliant_hand.io import atomic_save_npz
    from compliant_hand.vision import TEACHNET_JOINTS
    from compliant_hand.vision.dataset import DATA_VERSION, ROBOT_VIEWS
    from compliant_hand.vision.render import PREPROCESS_VERSION
    from compliant_hand.vision.train import train

    n = 20
    shard = {
        "human": np.zeros((n, 100, 100), np.uint8),
        "robot": np.zeros((n, ROBOT_VIEWS, 100, 100), np.uint8),
        "joints": np.zeros((n, 22), np.float32),
        "subject": np.full(n, 2, np.int32),
        "keypoints": np.zeros((n, 21, 3), np.float32),
        "camera": np.zeros((n, ROBOT_VIEWS, 6), np.float32),
        "tip_error": np.zeros(n, np.float32),
        "data_version": np.array(DATA_VERSION),
    }
    atomic_save_npz(tmp_path / "s2.npz", **shard)
    atomic_save_npz(tmp_path / "s1.npz", **dict(shard, subject=np.full(n, 1, np.int32)))
    manifest = {
        "joints": list(TEACHNET_JOINTS),
        "preprocess": PREPROCESS_VERSION,
        "data_version": DATA_VERSION,
        "shards": {
            "1": {"split": "val", "frames": n, "file": "s1.npz"},
            "2": {"split": "train", "frames": n, "file": "s2.npz"},
        },
    }
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(InvalidParameterError, match="20 training frames, fewer than one batch"):
        train(tmp_path, tmp_path / "run", epochs=1, progress=False)
    with pytest.raises(InvalidParameterError, match="max_train must be >= 64"):
        train(tmp_path, tmp_path / "run", epochs=1, max_train=10, progress=False)


# ---------------------------------------------------------------------------- the real command
@pytest.mark.parametrize(
    "argv",
    [
        ["run", "turn_cap", "--trials", "0"],
        ["run", "turn_cap", "--out", "{file}"],
        ["replay", "{text}"],
    ],
    ids=" ".join,
)
def test_console_command_refuses_in_one_line(files, argv):
    argv = [a.format(file=files["file"], text=files["text"]) for a in argv]
    t0 = time.perf_counter()
    res = subprocess.run(
        [sys.executable, "-m", "compliant_hand.cli", *argv], capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 2, res
    assert res.stderr.count("\n") == 1 and res.stderr.startswith("error: "), res.stderr
    assert "Traceback" not in res.stderr
    assert time.perf_counter() - t0 < 2 * FAST_S
