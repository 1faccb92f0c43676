"""Dataset generation: contents, subject split, atomic shards and resume without duplicates."""

from __future__ import annotations

import json

import numpy as np
import pytest

from compliant_hand.exceptions import ModelLoadError
from compliant_hand.io import atomic_save_npz, load_npz
from compliant_hand.vision import TEACHNET_JOINTS
from compliant_hand.vision.dataset import DATA_VERSION, build_dataset, load_split, split_of


def test_split_is_by_subject():
    assert [split_of(s) for s in (0, 1, 2, 9, 10, 11, 23)] == [
        "test",
        "val",
        "train",
        "train",
        "test",
        "val",
        "train",
    ]


def test_build_resume_and_load(tmp_path):
    from compliant_hand.vision.render import RenderBackendError

    out = tmp_path / "d"
    try:
        m = build_dataset(out, 6, per_subject=3, workers=1, progress=False)
    except RenderBackendError as exc:
        pytest.skip(str(exc))
    assert m["frames"] == 6 and m["joints"] == list(TEACHNET_JOINTS)
    assert m["data_version"] == DATA_VERSION == "teachnet-synth-v3" and m["views"] == 3
    a = load_npz(out / "shard_00001.npz")
    assert a["human"].shape == (3, 100, 100) and a["human"].dtype == np.uint8
    assert a["robot"].shape == (3, 3, 100, 100) and a["joints"].shape == (3, 22)  # 3 robot views
    assert a["camera"].shape == (3, 3, 6) and a["pose"].shape == (3, 20)
    assert not np.array_equal(a["robot"][:, 0], a["robot"][:, 1])  # other cameras
    assert np.all(a["subject"] == 1) and str(a["data_version"]) == DATA_VERSION
    # simulate a run killed after shard 0: drop shard 1 from disk and from the manifest
    (out / "shard_00001.npz").unlink()
    manifest = json.loads((out / "manifest.json").read_text())
    del manifest["shards"]["1"]
    (out / "manifest.json").write_text(json.dumps(manifest))
    before0 = (out / "shard_00000.npz").stat().st_mtime_ns
    m2 = build_dataset(out, 6, per_subject=3, workers=1, progress=False)
    assert m2["frames"] == 6 and sorted(m2["shards"]) == ["0", "1"]
    assert (out / "shard_00000.npz").stat().st_mtime_ns == before0  # finished shard untouched
    b = load_npz(out / "shard_00001.npz")
    assert np.array_equal(a["human"], b["human"]) and np.array_equal(
        a["joints"], b["joints"]
    )  # deterministic
    assert not list(out.glob("*.tmp"))
    test = load_split(out, "test")
    assert np.all(test["subject"] == 0) and len(test["joints"]) == 3
    with pytest.raises(Exception, match="different configuration"):
        build_dataset(out, 6, per_subject=4, workers=1, progress=False)
    with pytest.raises(Exception, match="different configuration"):
        build_dataset(out, 6, per_subject=3, workers=1, progress=False, views=1)
    # an old (v2, unversioned) shard copied into a v3 dataset is refused, never mixed in
    old = {k: v for k, v in load_npz(out / "shard_00000.npz").items() if k != "data_version"}
    atomic_save_npz(out / "shard_00000.npz", **old)
    with pytest.raises(ModelLoadError, match="data version .* differs .* never mixed"):
        load_split(out, "test")


def test_held_out_shards_are_generated_first(tmp_path, monkeypatch):
    import compliant_hand.vision.dataset as ds

    order = []

    def fake(args):
        order.append(args[1])
        n = args[2]
        arrays = {
            "human": np.zeros((n, 100, 100), np.uint8),
            "subject": np.full(n, args[1], np.int32),
        }
        return {"subject": args[1], "frames": n, "split": split_of(args[1]), "file": args[3]}, arrays

    monkeypatch.setattr(ds, "_job", fake)
    build_dataset(tmp_path / "d", 24, per_subject=1, workers=1, progress=False)
    assert order[:6] == [0, 10, 20, 1, 11, 21] and sorted(order) == list(range(24))
