"""Training of TeachNet (two-branch) and the human-only baseline; resumable.

``compliant-hand teachnet train --data DIR --out DIR --epochs E --seed S --model two_branch|human_only``

* Adam (lr 1e-3, cosine decay to 5 % over the run), batch 64, CPU, ``torch.set_num_threads``
  at most 2 by default.
* Data v3 (several robot views per pair): each sample's robot image is view 0 (the human
  image's camera) with probability 1/2, else one of the other views; the consistency loss
  is taken on the view-0 samples only. Augmentation
  (:func:`~compliant_hand.vision.views.augment_pairs`): one in-plane rotation (±30°),
  scale and shift per sample on the human image and its robot image, plus a depth offset
  and depth-range scale of the human hand pixels. Data v2 (one view) keeps the old
  augmentation (:func:`augment`: depth offset, shift of up to 4 px).
* After every epoch: validation MAE on the held-out *validation subjects*, ``last.*``
  (full fp32 model + Adam state, safetensors + JSON: the resume point) and, when the
  validation MAE improved, ``best.safetensors`` + ``best.json`` (fp16, the deliverable).
  Re-running the same command resumes after the last finished epoch; shuffling is seeded
  per epoch with ``(seed, epoch)``, so a resumed run sees the same batches.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from compliant_hand.exceptions import InvalidParameterError, ModelLoadError
from compliant_hand.io import atomic_write_bytes, atomic_write_json
from compliant_hand.vision.teachnet import (
    DEFAULT_WIDTHS,
    MODELS,
    TeachNet,
    human_branch_parameters,
    save_checkpoint,
)

BATCH = 64
LR = 1e-3
TRAINABLE_VERSIONS = ("teachnet-synth-v2", "teachnet-synth-v3")


def joint_ranges(hand=None) -> tuple[np.ndarray, np.ndarray]:
    """Output normalisation: the HandModel limits of the 22 TeachNet joints, by name."""
    from compliant_hand.hand_model import HandModel
    from compliant_hand.vision import TEACHNET_JOINTS

    hand = hand or HandModel.shadow_hand()
    idx = [hand.joint_index(n) for n in TEACHNET_JOINTS]
    return np.asarray(hand.lower)[idx].astype(np.float32), np.asarray(hand.upper)[idx].astype(np.float32)


def to_tensor(img_u8: np.ndarray) -> torch.Tensor:
    """uint8 images (B, 100, 100) -> float tensor (B, 1, 100, 100) in [-1, 1]."""
    return torch.from_numpy(img_u8).float().div_(127.5).sub_(1.0).unsqueeze(1)


def augment(x: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    """Training augmentation of human images: one depth offset per image, a small shift."""
    B = x.shape[0]
    hand = x < 0.999
    off = (torch.rand(B, 1, 1, 1, generator=gen) - 0.5) * 0.3
    x = torch.where(hand, (x + off).clamp(-1, 1), x)
    dx, dy = (torch.randint(-4, 5, (2,), generator=gen)).tolist()
    x = torch.roll(x, shifts=(dy, dx), dims=(2, 3))
    return x


def _save_state(path: Path, net: TeachNet, opt: torch.optim.Optimizer, meta: dict) -> None:
    from safetensors.torch import save

    tensors = {f"model.{k}": v.contiguous() for k, v in net.state_dict().items()}
    for i, st in opt.state_dict()["state"].items():
        for k, v in st.items():
            tensors[f"opt.{i}.{k}"] = (v if torch.is_tensor(v) else torch.tensor(v)).contiguous().float()
    atomic_write_bytes(path.with_suffix(".safetensors"), save(tensors))
    atomic_write_json(path.with_suffix(".json"), meta)


def _load_state(path: Path, net: TeachNet, opt: torch.optim.Optimizer) -> dict:
    from safetensors.torch import load_file

    meta = json.loads(path.with_suffix(".json").read_text())
    tensors = load_file(str(path.with_suffix(".safetensors")))
    net.load_state_dict({k[6:]: v for k, v in tensors.items() if k.startswith("model.")})
    sd = opt.state_dict()
    state: dict[int, dict[str, torch.Tensor]] = {}
    for key, v in tensors.items():
        if key.startswith("opt."):
            _, i, name = key.split(".", 2)
            state.setdefault(int(i), {})[name] = v
    sd["state"] = state
    opt.load_state_dict(sd)
    return meta


@torch.no_grad()
def predict(net: TeachNet, images_u8: np.ndarray, batch: int = 256) -> np.ndarray:
    """Joint angles (n, 22) [rad] for uint8 images, eval mode, batched."""
    net.eval()
    out = [net(to_tensor(images_u8[i : i + batch])).numpy() for i in range(0, len(images_u8), batch)]
    return np.concatenate(out)


def train(
    data: str | Path,
    out: str | Path,
    *,
    epochs: int = 10,
    seed: int = 0,
    model: str = "two_branch",
    threads: int = 2,
    widths=DEFAULT_WIDTHS,
    max_train: int | None = None,
    progress: bool = True,
    w_cons: float = 1.0,
) -> dict:
    """Train (or resume) into ``out``; returns the final sidecar metadata."""
    from compliant_hand.vision.dataset import load_split
    from compliant_hand.vision.render import PREPROCESS_VERSION

    if model not in MODELS:
        raise InvalidParameterError(f"model must be one of {MODELS}, got {model!r}")
    if epochs < 1:
        raise InvalidParameterError(f"epochs must be >= 1, got {epochs}")
    if max_train is not None and max_train < BATCH:
        raise InvalidParameterError(f"max_train must be >= {BATCH} (one batch), got {max_train}")
    torch.set_num_threads(max(1, min(int(threads), 2)))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tr = load_split(data, "train", max_frames=max_train)
    if len(tr["joints"]) < BATCH:
        raise InvalidParameterError(
            f"{data}: {len(tr['joints'])} training frames, fewer than one batch ({BATCH}); "
            "make more with `compliant-hand teachnet dataset --pairs N`"
        )
    va = load_split(data, "val")
    if str(tr["manifest_version"]) not in TRAINABLE_VERSIONS:
        raise ModelLoadError(
            f"{data}: data version {tr['manifest_version']}, this code trains on {TRAINABLE_VERSIONS}"
        )
    if str(tr["manifest_preprocess"]) != PREPROCESS_VERSION:
        raise ModelLoadError(
            f"{data}: made with preprocessing {tr['manifest_preprocess']}, expected {PREPROCESS_VERSION}"
        )
    lo, hi = joint_ranges()
    torch.manual_seed(seed)
    net = TeachNet(lo, hi, widths=widths, model=model)
    opt = torch.optim.Adam(net.parameters(), lr=LR)
    n = len(tr["joints"])
    steps_per_epoch = n // BATCH
    total_steps = steps_per_epoch * epochs
    config = {
        "data": str(data),
        "epochs": epochs,
        "seed": seed,
        "model": model,
        "widths": list(widths),
        "batch": BATCH,
        "lr": LR,
        "train_frames": n,
        "w_cons": w_cons,
    }
    robot_np = tr["robot"]
    views = 1 if robot_np.ndim == 3 else int(robot_np.shape[1])
    if views > 1:
        from compliant_hand.vision.views import AUGMENT_VERSION

        config.update(views=views, augment=AUGMENT_VERSION, data_version=str(tr["manifest_version"]))
    meta: dict[str, Any] = {
        "config": config,
        "epoch": 0,
        "history": [],
        "best_val_mae": math.inf,
        "train_seconds": 0.0,
    }
    last = out / "last"
    if last.with_suffix(".json").exists():
        old = _load_state(last, net, opt)
        if old["config"] != config:
            raise InvalidParameterError(
                f"{out} holds a run with another configuration: {old['config']} != {config}"
            )
        meta = old
    human_all = torch.from_numpy(tr["human"])
    robot_all = torch.from_numpy(robot_np)
    target_all = torch.from_numpy(tr["joints"]).float()
    for epoch in range(meta["epoch"], epochs):
        t0 = time.time()
        net.train()
        gen = torch.Generator().manual_seed(seed * 100003 + epoch)
        perm = torch.randperm(n, generator=gen)
        bar: Any = range(steps_per_epoch)  # or a tqdm wrapper (untyped)
        if progress:
            from tqdm import tqdm

            bar = tqdm(bar, desc=f"{model} epoch {epoch + 1}/{epochs}", unit="batch", leave=False)
        sums: dict[str, float] = {}
        for b in bar:
            step = epoch * steps_per_epoch + b
            for g in opt.param_groups:
                g["lr"] = LR * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * step / total_steps)))
            idx = perm[b * BATCH : (b + 1) * BATCH]
            if views > 1:
                from compliant_hand.vision.views import augment_pairs, pick_views

                view = pick_views(len(idx), views, gen)
                h, r = augment_pairs(
                    to_tensor(human_all[idx].numpy()), to_tensor(robot_all[idx, view].numpy()), gen
                )
                losses = net.losses(h, r, target_all[idx], w_cons=w_cons, cons_mask=view == 0)
            else:
                h = augment(to_tensor(human_all[idx].numpy()), gen)
                r = to_tensor(robot_all[idx].numpy())
                losses = net.losses(h, r, target_all[idx], w_cons=w_cons)
            opt.zero_grad(set_to_none=True)
            losses["total"].backward()
            opt.step()
            for k, v in losses.items():
                sums[k] = sums.get(k, 0.0) + float(v.detach())
            if progress and b % 10 == 0:
                bar.set_postfix(loss=f"{float(losses['total']):.4f}")
        pred = predict(net, va["human"])
        val_mae = float(np.mean(np.abs(pred - va["joints"])))
        meta["epoch"] = epoch + 1
        meta["train_seconds"] = round(meta["train_seconds"] + time.time() - t0, 1)
        meta["history"].append(
            {
                "epoch": epoch + 1,
                "val_mae": round(val_mae, 5),
                **{k: round(v / steps_per_epoch, 6) for k, v in sums.items()},
            }
        )
        if progress:
            print(
                f"epoch {epoch + 1}/{epochs}: loss {sums['total'] / steps_per_epoch:.4f} "
                f"val MAE {val_mae:.4f} rad "
                f"({meta['train_seconds']:.0f} s)",
                flush=True,
            )
        if val_mae < meta["best_val_mae"]:
            meta["best_val_mae"] = val_mae
            meta["best_epoch"] = epoch + 1
            save_checkpoint(net, out / "best.safetensors", _sidecar(meta, tr, PREPROCESS_VERSION, net))
        _save_state(last, net, opt, meta)
    return json.loads((out / "best.json").read_text())


def _sidecar(meta: dict, tr: dict, preprocess: str, net: TeachNet) -> dict:
    return {
        "preprocess": preprocess,
        "data_version": str(tr["manifest_version"]),
        "normalisation": (
            "q = lo + y * (hi - lo), lo/hi = HandModel limits; input 1x100x100 in [-1, 1], background +1"
        ),
        "human_branch_parameters": human_branch_parameters(net),
        "train": {k: meta[k] for k in ("config", "epoch", "history", "train_seconds")},
        "metrics": {"val_mae": round(float(meta["best_val_mae"]), 5), "best_epoch": meta.get("best_epoch")},
    }
