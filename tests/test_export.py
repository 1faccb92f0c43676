"""compliant-hand export: HDF5 (robomimic) and LeRobot v3 read back against the episode logs."""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

h5py = pytest.importorskip("h5py", reason="the export extra is not installed")
pa = pytest.importorskip("pyarrow", reason="the export extra is not installed")
pq = pytest.importorskip("pyarrow.parquet")

from compliant_hand.campaigns.compare import compare  # noqa: E402
from compliant_hand.envs.progress import progress_metric  # noqa: E402
from compliant_hand.export import ExportError, export  # noqa: E402
from compliant_hand.results import EpisodeLog  # noqa: E402

TASK = "touch_mouse"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("export") / "cmp"
    compare([TASK], ["fixed"], 2, out, executor="serial", figures=False, progress=False)
    return out


def _logs(run_dir: Path) -> list[tuple[str, EpisodeLog]]:
    paths = sorted((run_dir / "episodes" / TASK / "fixed").glob("seed_*.npz"))
    return [(p.relative_to(run_dir).as_posix(), EpisodeLog.load(p)) for p in paths]


def test_hdf5_matches_the_episode_logs(run_dir, tmp_path):
    import mujoco

    out = tmp_path / "demo.hdf5"
    summary = export(run_dir, "hdf5", out)
    logs = _logs(run_dir)
    assert summary["episodes"] == 2
    with h5py.File(out, "r") as f:
        data = f["data"]
        assert sorted(data) == ["demo_0", "demo_1"]
        assert data.attrs["total"] == sum(len(log.arrays["t"]) for _, log in logs)
        env_args = json.loads(data.attrs["env_args"])
        assert env_args["env_name"] == f"compliant_hand/{TASK}-v0" and env_args["type"] == 2
        assert env_args["env_kwargs"]["controller"] == "fixed"
        for i, (rel, log) in enumerate(logs):  # seeds in order
            g = data[f"demo_{i}"]
            assert g.attrs["source_file"] == rel and g.attrs["seed"] == i
            n = len(log.arrays["t"])
            assert g.attrs["num_samples"] == n
            np.testing.assert_array_equal(g["obs/q"][()], log.arrays["q"])
            np.testing.assert_array_equal(g["obs/v"][()], log.arrays["v"])
            np.testing.assert_array_equal(g["obs/object_pose"][()], log.arrays["objects"])
            np.testing.assert_array_equal(g["obs/stiffness"][()], log.arrays["stiffness"])
            np.testing.assert_array_equal(g["actions"][()], log.arrays["q_des"])
            assert g["states"].shape == (n, 2 * log.arrays["q"].shape[1] + 7 * log.arrays["objects"].shape[1])
            assert g["obs/contact_force"].shape == (n, 5) and (g["obs/contact_force"][()] >= 0).all()
            dones = g["dones"][()]
            assert dones[-1] == 1 and dones[:-1].sum() == 0
            name = progress_metric(log.meta["task"]["success"]["kind"])
            assert g["rewards"][()].sum() == pytest.approx(log.metrics[name])
            assert json.loads(g.attrs["metrics"]) == pytest.approx(log.metrics)
            model = mujoco.MjModel.from_xml_string(g.attrs["model_file"])
            names = [model.body(b).name for b in range(model.nbody)]
            assert names == log.meta["body_names"]
        assert [n.decode() for n in f["mask/fixed"][()]] == ["demo_0", "demo_1"]


def test_lerobot_v3_matches_the_episode_logs(run_dir, tmp_path):
    out = tmp_path / "lerobot"
    export(run_dir, "lerobot", out)
    logs = _logs(run_dir)
    info = json.loads((out / "meta" / "info.json").read_text())
    lengths = [len(log.arrays["t"]) for _, log in logs]
    assert info["codebase_version"] == "v3.0" and info["fps"] == 100
    assert info["total_episodes"] == 2 and info["total_frames"] == sum(lengths)
    nv = logs[0][1].arrays["q"].shape[1]
    assert info["features"]["observation.state"] == {
        "dtype": "float32",
        "shape": [nv],
        "names": logs[0][1].meta["joint_names"],
        "fps": 100,
    }
    frames = pq.read_table(out / info["data_path"].format(chunk_index=0, file_index=0))
    episodes = pq.read_table(out / "meta" / "episodes" / "chunk-000" / "file-000.parquet").to_pylist()
    tasks = pq.read_table(out / "meta" / "tasks.parquet").to_pylist()
    assert tasks == [{"task_index": 0, "task": TASK}]
    assert frames.num_rows == sum(lengths)
    assert set(info["features"]) == set(frames.column_names)
    ep_index = frames.column("episode_index").to_numpy()
    index = frames.column("index").to_numpy()
    np.testing.assert_array_equal(index, np.arange(sum(lengths)))
    state = np.stack(frames.column("observation.state").to_numpy(zero_copy_only=False))
    action = np.stack(frames.column("action").to_numpy(zero_copy_only=False))
    done = frames.column("next.done").to_numpy(zero_copy_only=False)
    for i, ((rel, log), row) in enumerate(zip(logs, episodes, strict=True)):
        a, b = row["dataset_from_index"], row["dataset_to_index"]
        assert (row["episode_index"], row["length"], row["tasks"], row["source_file"]) == (
            i,
            b - a,
            [TASK],
            rel,
        )
        assert (ep_index[a:b] == i).all() and b - a == lengths[i]
        np.testing.assert_array_equal(state[a:b], log.arrays["q"].astype(np.float32))
        np.testing.assert_array_equal(action[a:b], log.arrays["q_des"].astype(np.float32))
        ts = frames.column("timestamp").to_numpy()[a:b]
        np.testing.assert_allclose(ts, log.arrays["t"] - log.arrays["t"][0], atol=1e-6)
        assert done[b - 1] and not done[a : b - 1].any()
        assert row["stats/observation.state/max"] == pytest.approx(log.arrays["q"].max(axis=0), rel=1e-6)
    stats = json.loads((out / "meta" / "stats.json").read_text())
    assert stats["observation.state"]["count"] == [sum(lengths)]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_bad_input_is_refused_with_the_reason(run_dir, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ExportError, match="no episode logs"):
        export(empty, "lerobot", tmp_path / "a")
    mixed = tmp_path / "mixed"
    shutil.copytree(run_dir / "episodes", mixed / "episodes")
    rel = "episodes/touch_mouse/fixed/seed_1.npz"
    log = EpisodeLog.load(mixed / rel)
    log.meta["run_key"] = "0.0.1|" + log.meta["run_key"].split("|", 1)[1]
    log.save(mixed / rel)
    with pytest.raises(ExportError, match=r"different compliant_hand versions.*0\.0\.1") as err:
        export(mixed, "lerobot", tmp_path / "b")
    assert "\n" not in str(err.value)
    log.meta["run_key"] = EpisodeLog.load(run_dir / rel).meta["run_key"]
    log.meta["task"] = dict(log.meta["task"], name="grasp_ball")
    log.save(mixed / "episodes/grasp_ball/fixed/seed_1.npz")
    (mixed / rel).unlink()
    with pytest.raises(ExportError, match="different tasks.*--task"):
        export(mixed, "lerobot", tmp_path / "c")
    with pytest.raises(ExportError, match="no episodes of task 'open_door'"):
        export(mixed, "hdf5", tmp_path / "d.hdf5", task="open_door")
    assert export(mixed, "lerobot", tmp_path / "e", task=TASK)["episodes"] == 1
    with pytest.raises(ExportError, match="exists"):
        export(mixed, "lerobot", tmp_path / "e", task=TASK)
    with pytest.raises(ExportError, match="unknown export format"):
        export(mixed, "zarr", tmp_path / "f")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_the_export_command(run_dir, tmp_path, capsys):
    from compliant_hand.cli import export as cli_export

    parser = argparse.ArgumentParser()
    cli_export.register(parser.add_subparsers(dest="command"))
    out = tmp_path / "d.hdf5"
    args = parser.parse_args(["export", str(run_dir), "--format", "hdf5", "--out", str(out), "--no-scene"])
    assert args.func(args) == 0
    assert "2 episodes" in capsys.readouterr().out
    with h5py.File(out, "r") as f:
        assert "model_file" not in f["data/demo_0"].attrs
