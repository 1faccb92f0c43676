"""TeachNet network, losses, checkpoints (safetensors only), and the shipped weights."""

from __future__ import annotations

import json
import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("safetensors")

from compliant_hand.exceptions import ModelLoadError  # noqa: E402
from compliant_hand.io import load_npz  # noqa: E402
from compliant_hand.vision import TEACHNET_JOINTS  # noqa: E402
from compliant_hand.vision.evaluate import metrics  # noqa: E402
from compliant_hand.vision.teachnet import (  # noqa: E402
    SHIPPED,
    SHIPPED_BASELINE,
    CheckpointMismatchError,
    TeachNet,
    human_branch_parameters,
    load_checkpoint,
    save_checkpoint,
)
from compliant_hand.vision.train import joint_ranges  # noqa: E402

TESTSET = Path(__file__).resolve().parent / "data" / "teachnet_testset.npz"
# Stated bound for the shipped two-branch checkpoint on the committed held-out-subject
# test set (the measured value is in compliant_hand/vision/README.md; bound = measured + margin).
SHIPPED_MAX_MEAN_ERROR = 0.15  # [rad] (measured 0.124)

torch.set_num_threads(2)


@pytest.fixture(scope="module")
def ranges():
    return joint_ranges()


def test_shapes_and_parameter_budget(ranges):
    net = TeachNet(*ranges)
    assert human_branch_parameters(net) <= 3_000_000
    net.eval()
    with torch.no_grad():
        q = net(torch.zeros(3, 1, 100, 100))
        e, y = net.human(torch.zeros(3, 1, 100, 100))
    assert q.shape == (3, 22) and e.shape == (3, 128) and y.shape == (3, 22)
    lo, hi = (torch.as_tensor(r) for r in ranges)
    assert torch.allclose(net.to_rad(torch.zeros(1, 22)), lo[None]) and torch.allclose(
        net.to_rad(torch.ones(1, 22)), hi[None]
    )


def test_eval_mode_is_deterministic(ranges):
    torch.manual_seed(0)
    net = TeachNet(*ranges).eval()
    x = torch.rand(4, 1, 100, 100) * 2 - 1
    with torch.no_grad():
        a, b = net(x), net(x)
        c = net(x[:1])
    assert torch.equal(a, b)
    assert torch.allclose(a[:1], c, atol=1e-5)  # batch composition does not matter in eval mode


@pytest.mark.parametrize("kind", ["two_branch", "human_only"])
def test_two_batch_training_step_decreases_loss(ranges, kind):
    torch.manual_seed(0)
    net = TeachNet(*ranges, model=kind)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    g = torch.Generator().manual_seed(1)
    batches = [
        (
            torch.rand(16, 1, 100, 100, generator=g) * 2 - 1,
            torch.rand(16, 1, 100, 100, generator=g) * 2 - 1,
            torch.rand(16, 22, generator=g),
        )
        for _ in range(2)
    ]

    def total():
        net.eval()
        with torch.no_grad():
            return sum(float(net.losses(h, r, t)["total"]) for h, r, t in batches)

    before = total()
    net.train()
    for _ in range(3):
        for h, r, t in batches:
            loss = net.losses(h, r, t)
            assert ("cons" in loss) == (kind == "two_branch")
            opt.zero_grad()
            loss["total"].backward()
            opt.step()
    assert total() < before


def test_consistency_loss_does_not_train_the_teacher(ranges):
    net = TeachNet(*ranges)
    h, r, t = torch.rand(4, 1, 100, 100), torch.rand(4, 1, 100, 100), torch.rand(4, 22)
    net.losses(h, r, t)["cons"].backward()
    assert all(p.grad is None or float(p.grad.abs().sum()) == 0 for p in net.robot.parameters())
    assert any(p.grad is not None and float(p.grad.abs().sum()) > 0 for p in net.human.parameters())


def _saved(tmp_path, ranges) -> tuple[Path, TeachNet]:
    from compliant_hand.vision.render import PREPROCESS_VERSION

    torch.manual_seed(0)
    net = TeachNet(*ranges).eval()
    path = save_checkpoint(
        net, tmp_path / "ck.safetensors", {"preprocess": PREPROCESS_VERSION, "data_version": "x"}
    )
    return path, net


def test_checkpoint_round_trip_fp16(tmp_path, ranges):
    path, net = _saved(tmp_path, ranges)
    loaded, meta = load_checkpoint(path)
    assert meta["joints"] == list(TEACHNET_JOINTS) and meta["branches"] == ["human"]
    x = torch.rand(2, 1, 100, 100) * 2 - 1
    with torch.no_grad():
        assert torch.allclose(net(x), loaded(x), atol=2e-2)


def test_checkpoint_joint_order_mismatch_names_the_difference(tmp_path, ranges):
    path, _ = _saved(tmp_path, ranges)
    side = path.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta["joints"][9], meta["joints"][13] = meta["joints"][13], meta["joints"][9]
    side.write_text(json.dumps(meta))
    with pytest.raises(CheckpointMismatchError, match=r"joint order.*rh_RFJ4.*rh_MFJ4"):
        load_checkpoint(path)


def test_checkpoint_preprocessing_mismatch_names_the_difference(tmp_path, ranges):
    path, _ = _saved(tmp_path, ranges)
    with pytest.raises(CheckpointMismatchError, match="preprocessing differs.*cube0.2"):
        load_checkpoint(path, preprocess="cube0.2")


def test_checkpoint_for_another_hand_is_rejected(tmp_path, ranges):
    from compliant_hand.hand_model import HandModel

    path, _ = _saved(tmp_path, ranges)
    with pytest.raises(CheckpointMismatchError, match="joints not in"):
        load_checkpoint(path, hand=HandModel.allegro_hand())


def test_never_pickle(tmp_path, ranges, monkeypatch):
    path, _ = _saved(tmp_path, ranges)

    def boom(*a, **k):
        raise AssertionError("pickle used")

    monkeypatch.setattr(torch, "load", boom)
    monkeypatch.setattr(pickle, "load", boom)
    monkeypatch.setattr(pickle, "loads", boom)
    load_checkpoint(path)  # safetensors + JSON only
    pt = tmp_path / "other.pt"
    shutil.copy(path, pt)
    shutil.copy(path.with_suffix(".json"), pt.with_suffix(".json"))
    with pytest.raises(ModelLoadError, match="never pickle"):
        load_checkpoint(pt)
    path.write_bytes(b"\x80\x04not a safetensors file")
    with pytest.raises(ModelLoadError):
        load_checkpoint(path)


def test_metrics_acc_uses_the_max_joint_error():
    target = np.zeros((4, 22))
    pred = np.zeros((4, 22))
    pred[1, 3] = 0.15
    pred[2, :] = 0.05
    pred[3, 0] = 0.35
    m = metrics(pred, target)
    assert m["acc"] == {"0.1": 0.5, "0.15": 0.5, "0.2": 0.75, "0.25": 0.75, "0.3": 0.75, "0.4": 1.0}
    assert m["per_joint_mae"]["rh_FFJ4"] == pytest.approx((0.05 + 0.35) / 4)
    c = m["curves"]  # TeachNet's curves over 0-0.4 rad
    assert c["thresholds"][0] == 0.0 and c["thresholds"][-1] == 0.4 and len(c["thresholds"]) == 41
    i = c["thresholds"].index(0.2)
    assert c["max_error"][i] == 0.75 and c["max_error"][0] == 0.0
    # mean-error curve: frame means 0, 0.15/22, 0.05, 0.35/22 -> all < 0.06
    assert c["mean_error"][c["thresholds"].index(0.06)] == 1.0
    assert c["mean_error"][c["thresholds"].index(0.05)] == 0.75
    assert all(a <= b for a, b in zip(c["max_error"], c["mean_error"], strict=True))


def test_curves_are_plotted(tmp_path):
    from compliant_hand.vision.curves import plot

    rng = np.random.default_rng(0)
    m = metrics(rng.normal(0, 0.1, (50, 22)), np.zeros((50, 22)))
    paths = plot({"a": m, "b": m}, tmp_path / "e")
    assert [p.name for p in paths] == ["e_max_error.png", "e_mean_error.png", "e_per_joint.png"]
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in paths)


def test_consistency_mask_and_pair_augmentation(ranges):
    from compliant_hand.vision.views import augment_pairs, pick_views

    torch.manual_seed(0)
    net = TeachNet(*ranges)
    h, r, t = torch.rand(6, 1, 100, 100), torch.rand(6, 1, 100, 100), torch.rand(6, 22)
    none = torch.zeros(6, dtype=torch.bool)
    assert float(net.losses(h, r, t, cons_mask=none)["cons"].detach()) == 0.0
    mask = torch.tensor([True, False, True, False, False, False])
    net.eval()  # BN in eval: the per-sample embeddings do not depend on the batch
    full = net.losses(h[mask], r[mask], t[mask])["cons"]
    assert torch.allclose(net.losses(h, r, t, cons_mask=mask)["cons"], full, atol=1e-6)
    gen = torch.Generator().manual_seed(0)
    k = pick_views(1000, 3, gen)
    assert set(k.tolist()) == {0, 1, 2} and 0.4 < float((k == 0).float().mean()) < 0.6
    img = torch.ones(4, 1, 100, 100)
    img[:, :, 40:60, 45:55] = -0.2  # a "hand" on background +1
    ha, ra = augment_pairs(img.clone(), img.clone(), gen)
    assert ha.shape == img.shape and float(ha[:, :, :5, :5].min()) > 0.999  # background stays +1
    # the same warp on both images (the human one also gets a depth offset/scale)
    assert (ha < 0.999).float().sub((ra < 0.999).float()).abs().mean() < 0.01


@pytest.mark.skipif(not SHIPPED.exists(), reason="shipped checkpoint not present")
def test_shipped_checkpoint_beats_stated_error_on_committed_test_set():
    from compliant_hand.vision.train import predict

    data = load_npz(TESTSET)
    assert (
        len(set(data["subject"].tolist()) & set(range(1, 100, 10))) == 0
    )  # only test subjects (id % 10 == 0)
    net, meta = load_checkpoint(SHIPPED)
    assert meta["model"] == "two_branch" and meta["data_version"] == "teachnet-synth-v2"
    m = metrics(predict(net, data["human"]), data["joints"])
    assert m["mean"] <= SHIPPED_MAX_MEAN_ERROR, m["mean"]
    base, bmeta = load_checkpoint(SHIPPED_BASELINE)
    assert bmeta["model"] == "human_only"
    mb = metrics(predict(base, data["human"]), data["joints"])
    assert np.isfinite(mb["mean"])


TESTSET_V3 = Path(__file__).resolve().parent / "data" / "teachnet_testset_v3.npz"
# Stated bound for the shipped checkpoint on the committed data-v3 held-out set (320 frames,
# 8 held-out subjects, pose prior v3): measured 0.131 rad (README), bound = measured + margin.
SHIPPED_MAX_MEAN_ERROR_V3 = 0.15  # [rad]


@pytest.mark.skipif(not SHIPPED.exists(), reason="shipped checkpoint not present")
def test_shipped_checkpoint_on_committed_v3_test_set():
    from compliant_hand.vision.dataset import DATA_VERSION
    from compliant_hand.vision.train import predict

    data = load_npz(TESTSET_V3)
    assert str(data["data_version"]) == DATA_VERSION
    assert np.all(data["subject"] % 10 == 0) and len(np.unique(data["subject"])) == 8  # held out
    net, _ = load_checkpoint(SHIPPED)
    m = metrics(predict(net, data["human"]), data["joints"])
    assert m["mean"] <= SHIPPED_MAX_MEAN_ERROR_V3, m["mean"]


@pytest.mark.parametrize(
    "meta",
    [[], 3, "x", {"joints": list(TEACHNET_JOINTS)}, {"joints": 3, "lo": 0, "hi": 1, "preprocess": "p"}],
)
def test_malformed_sidecar_is_a_model_load_error(tmp_path, ranges, meta):
    path, _ = _saved(tmp_path, ranges)
    path.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(ModelLoadError, match="ck.json"):
        load_checkpoint(path)


def test_sidecar_with_bad_normalisation_is_rejected(tmp_path, ranges):
    path, _ = _saved(tmp_path, ranges)
    side = path.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta["lo"] = meta["lo"][:5]
    side.write_text(json.dumps(meta))
    with pytest.raises(ModelLoadError, match="lo/hi"):
        load_checkpoint(path)
