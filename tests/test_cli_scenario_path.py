"""A scenario file by path works wherever a task is asked, and ``run`` adds to its summary.

The README's recipe: copy a shipped scenario (and its scene, under ``scenes/`` next to
it), change it, run it by path. Results are filed under the ``name:`` in the file.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml

from compliant_hand import assets
from compliant_hand.cli import main
from compliant_hand.results import EpisodeLog
from compliant_hand.scenarios import SCENARIO_FILES_ENV

SOURCE = "touch_mouse"
NAME = "my_touch"


@pytest.fixture(autouse=True)
def _own_scenario_table(monkeypatch):
    monkeypatch.setenv(SCENARIO_FILES_ENV, "{}")


def _copy(folder: Path, name: str = NAME, noise: float = 0.02) -> Path:
    """The shipped scenario copied to ``folder`` with its scene, renamed, its noise changed."""
    (folder / "scenes").mkdir(parents=True, exist_ok=True)
    raw = yaml.safe_load((assets.tasks_dir() / f"{SOURCE}.yaml").read_text())
    shutil.copy(assets.tasks_dir() / raw["scene"], folder / raw["scene"])
    raw["name"] = name
    raw["teleop"]["noise_std"] = noise
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def _rows(summary_md: Path) -> list[tuple[str, str]]:
    rows = [line.split("|") for line in summary_md.read_text().splitlines() if line.startswith("| ")]
    return [(r[1].strip(), r[2].strip()) for r in rows[1:]]


def test_run_compare_faults_by_path_and_run_adds_to_the_summary(tmp_path, capsys, monkeypatch):
    scenario = _copy(tmp_path / "mine")
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out), "--workers", "1"]) == 0
    first = out / "episodes" / NAME / "adaptive" / "seed_0.npz"
    log = EpisodeLog.load(first)
    assert log.meta["task"]["name"] == NAME and log.meta["task"]["file"] == scenario.name
    assert log.meta["task"]["teleop"]["noise_std"] == 0.02  # the edited copy ran
    assert _rows(out / "summary.md") == [(NAME, "adaptive")]

    # a second run with another controller adds its row (the first one is kept)
    assert main(["run", str(scenario), "--controller", "fixed", "--out", str(out), "--workers", "1"]) == 0
    assert "summary.md: 2 condition(s)" in capsys.readouterr().out
    assert _rows(out / "summary.md") == [(NAME, "adaptive"), (NAME, "fixed")]
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["tasks"][NAME]) == {"adaptive", "fixed"}

    # compare by path resumes from the same episode files (only position is new)
    stamp = first.stat().st_mtime_ns
    assert (
        main(["compare", "--tasks", str(scenario), "--trials", "1", "--out", str(out), "--workers", "1"]) == 0
    )
    assert first.stat().st_mtime_ns == stamp
    three = [(NAME, "adaptive"), (NAME, "fixed"), (NAME, "position")]
    assert _rows(out / "summary.md") == three
    # a run after the compare keeps the compare's conditions too
    assert main(["run", str(scenario), "--controller", "fixed", "--out", str(out), "--workers", "1"]) == 0
    assert _rows(out / "summary.md") == three

    # faults by path: results under the scenario's name
    fout = tmp_path / "faults"
    argv = ["faults", "--tasks", str(scenario), "--controllers", "fixed", "--faults", "none"]
    assert main([*argv, "--trials", "1", "--out", str(fout), "--workers", "1", "--quiet"]) == 0
    record = json.loads((fout / "runs" / "none" / NAME / "fixed" / "seed_0.json").read_text())
    assert record["task"] == NAME and "error" not in record

    # an edited scenario: its old episodes are not summarised as if current
    run_after_edit = tmp_path / "out2"
    shutil.copytree(out, run_after_edit)
    scenario.write_text(scenario.read_text().replace("noise_std: 0.02", "noise_std: 0.025"))
    monkeypatch.setenv(SCENARIO_FILES_ENV, "{}")
    argv = ["run", str(scenario), "--controller", "fixed", "--out", str(run_after_edit), "--workers", "1"]
    capsys.readouterr()
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "left out of the summary (made with another scenario" in printed
    assert f"{NAME}/adaptive (1 of 1)" in printed and f"{NAME}/position (1 of 1)" in printed
    assert _rows(run_after_edit / "summary.md") == [(NAME, "fixed")]


def test_copy_keeping_a_registered_name_is_refused(tmp_path, capsys):
    scenario = _copy(tmp_path, name=SOURCE)
    assert main(["run", str(scenario), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"its name '{SOURCE}' is a registered task" in err[0]


def test_a_bad_scenario_file_names_the_key(tmp_path, capsys):
    scenario = _copy(tmp_path)
    scenario.write_text(scenario.read_text().replace("duration:", "durration:"))
    assert main(["run", str(scenario), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "durration" in err[0] and "allowed" in err[0]


def test_replay_of_an_episode_from_a_scenario_file(tmp_path, capsys, monkeypatch):
    pytest.importorskip("meshcat")
    import dataclasses

    from compliant_hand.controllers.registry import make_controller
    from compliant_hand.rollout import run_episode
    from compliant_hand.scenarios import make_task

    scenario = _copy(tmp_path)
    task = make_task(scenario)
    task.spec = dataclasses.replace(task.spec, duration=0.3)
    path = run_episode(task, make_controller("fixed", task.hand)).save(tmp_path / "episode.npz")
    monkeypatch.setenv(SCENARIO_FILES_ENV, "{}")  # a new shell: the name is not known
    html = tmp_path / "r.html"
    assert main(["replay", str(path), "--html", str(html)]) == 2
    err = capsys.readouterr().err
    assert f"task '{NAME}', which is not registered" in err and "--task FILE.yaml" in err
    assert main(["replay", str(path), "--html", str(html), "--task", str(scenario), "--fps", "10"]) == 0
    assert html.stat().st_size > 100_000
