"""Executors: serial and process give the same summary, resume across executors, shipped files, errors."""

from __future__ import annotations

import argparse
import json
import os
import shutil
from pathlib import Path

import pytest

from compliant_hand import shipping
from compliant_hand.campaigns import grid
from compliant_hand.campaigns.compare import compare
from compliant_hand.campaigns.grid import ship_controller_config, ship_scenario
from compliant_hand.cli.executor import add_executor_arguments, executor_from_args
from compliant_hand.exceptions import CompliantHandError
from compliant_hand.executors import (
    ExecutorError,
    ProcessExecutor,
    RayExecutor,
    SerialExecutor,
    execute,
    make_executor,
)
from compliant_hand.results import EpisodeLog
from compliant_hand.shipping import run_shipped

TASK = "touch_mouse"  # the shortest registered task (5 s)
CONTROLLERS = ["adaptive", "fixed"]


def _summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())["tasks"]


def _stamp(path: Path) -> tuple[int, int]:
    st = path.stat()
    return st.st_ino, st.st_mtime_ns


def test_serial_and_process_give_the_same_summary_and_resume_each_other(tmp_path):
    a, b, c = tmp_path / "serial", tmp_path / "process", tmp_path / "mixed"
    kw = dict(figures=False, progress=False)
    compare([TASK], CONTROLLERS, 2, a, executor="serial", **kw)
    compare([TASK], CONTROLLERS, 2, b, executor="process", workers=2, **kw)
    assert _summary(a) == _summary(b)
    # a half-finished run made by one executor is finished by another: seed 0 is not redone
    for ctrl in CONTROLLERS:
        src = a / "episodes" / TASK / ctrl / "seed_0.npz"
        dst = c / "episodes" / TASK / ctrl / "seed_0.npz"
        dst.parent.mkdir(parents=True)
        shutil.copy2(src, dst)
    stamps = {p: _stamp(p) for p in c.rglob("*.npz")}
    compare([TASK], CONTROLLERS, 2, c, executor="process", workers=2, **kw)
    assert {p: _stamp(p) for p in stamps} == stamps
    assert _summary(c) == _summary(a)
    # the driver wrote the run key and no temp file is left behind
    log = EpisodeLog.load(c / "episodes" / TASK / "fixed" / "seed_1.npz")
    assert log.meta["run_key"].split("|")[1].startswith(f"{TASK}:")
    assert not [p for p in tmp_path.rglob("*") if p.name.startswith(".")]


def test_shipped_files_are_materialised_by_hash(tmp_path, monkeypatch):
    """What a Ray worker does, without Ray: files arrive as bytes keyed by hash, land in the cache."""
    monkeypatch.setenv("COMPLIANT_HAND_CACHE", str(tmp_path / "cache"))
    scenario, config = ship_scenario(TASK), ship_controller_config("fixed")
    assert [rel for rel, _ in scenario.files] == [f"{TASK}.yaml", f"scenes/{TASK}.xml"]
    blobs = {sha: s.read(rel) for s in (scenario, config) for rel, sha in s.files}

    def job(args):
        task = grid.cached_task(args[0])
        return task.spec.path, task.spec.content_hash(), grid.load_controller_config(args[1])

    monkeypatch.setattr(grid, "_TASKS", {})
    path, digest, cfg = run_shipped(job, (scenario, config), blobs)
    assert path == tmp_path / "cache" / scenario.digest / f"{TASK}.yaml"
    assert (tmp_path / "cache" / scenario.digest / "scenes" / f"{TASK}.xml").is_file()
    from compliant_hand.controllers.registry import controller_config
    from compliant_hand.scenarios import load_scenario

    assert digest == load_scenario(TASK).content_hash()  # same content -> same run key
    assert cfg == controller_config("fixed")
    # a missing or corrupted file is refused, naming it
    monkeypatch.setattr(shipping, "_VERIFIED", set())
    shutil.rmtree(tmp_path / "cache")
    with pytest.raises(CompliantHandError, match="not sent"):
        run_shipped(lambda s: s.path(), config, {})
    bad = {sha: b"x" + data for sha, data in blobs.items()}
    with pytest.raises(CompliantHandError, match="corrupted"):
        run_shipped(lambda s: s.path(), config, bad)
    with pytest.raises(CompliantHandError, match="compliant_hand .* the driver 0.0.0"):
        run_shipped(lambda s: s.path(), config, blobs, "0.0.0")


def test_a_file_changed_mid_campaign_is_refused(tmp_path, monkeypatch):
    folder = tmp_path / "cfg"
    folder.mkdir()
    (folder / "fixed.yaml").write_text("bandwidth_hz: 5.0\n")
    shipped = shipping.ship_files(folder, ["fixed.yaml"])
    (folder / "fixed.yaml").write_text("bandwidth_hz: 50.0\n")
    monkeypatch.setattr(shipping, "_VERIFIED", set())
    with pytest.raises(CompliantHandError, match="changed while the campaign ran"):
        shipped.path()
    with pytest.raises(CompliantHandError, match="changed while the campaign ran"):
        shipped.read("fixed.yaml")


def _square(x: int) -> int:
    if x == 3:
        raise ValueError("three is refused")
    return x * x


@pytest.mark.parametrize("kind", ["serial", "process"])
def test_execute_hands_results_to_the_driver_and_reraises(kind):
    seen = []
    out = execute(
        _square, [1, 2], executor=kind, workers=2, progress=False, on_result=lambda j, r: seen.append((j, r))
    )
    assert sorted(out) == [1, 4] and sorted(seen) == [(1, 1), (2, 4)]
    seen.clear()
    with pytest.raises(ValueError, match="three"):
        execute(
            _square,
            [1, 3, 2],
            executor=kind,
            workers=2,
            progress=False,
            on_result=lambda j, r: seen.append(j),
        )
    if kind == "process":  # the others still finished and were handed over
        assert sorted(seen) == [1, 2]


def test_make_executor_and_cli_arguments():
    assert isinstance(make_executor(None), ProcessExecutor)
    assert isinstance(make_executor("serial"), SerialExecutor)
    assert make_executor("process", workers=3).workers == 3
    with pytest.raises(ExecutorError, match="unknown executor 'threads'; valid: serial, process, ray"):
        make_executor("threads")
    with pytest.raises(ExecutorError, match="needs the ray executor"):
        make_executor("process", ray_address="127.0.0.1:6379")
    with pytest.raises(ExecutorError, match="HOST:PORT"):
        RayExecutor("no-port-here")
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=None)
    add_executor_arguments(parser)
    assert isinstance(executor_from_args(parser.parse_args([])), ProcessExecutor)
    ex = executor_from_args(parser.parse_args(["--executor", "serial"]))
    assert isinstance(ex, SerialExecutor)
    with pytest.raises(SystemExit):
        parser.parse_args(["--executor", "threads"])
    with pytest.raises(ExecutorError, match="needs the ray executor"):
        executor_from_args(parser.parse_args(["--ray-address", "auto"]))


def test_dataset_generation_runs_through_the_executor(tmp_path, monkeypatch):
    """teachnet dataset: shards come back to the driver, which writes them (fake generator)."""
    import numpy as np

    from compliant_hand.vision import dataset

    def fake(seed, subject, n, views=1):
        arrays = {"joints": np.full((n, 22), float(subject), np.float32)}
        return arrays, {"subject": subject, "frames": n, "split": dataset.split_of(subject)}

    monkeypatch.setattr(dataset, "generate_shard", fake)
    m = dataset.build_dataset(tmp_path, 6, per_subject=2, executor="serial", progress=False)
    assert m["frames"] == 6 and sorted(m["shards"]) == ["0", "1", "2"]
    assert np.load(tmp_path / "shard_00002.npz")["joints"][0, 0] == 2.0
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".")]
