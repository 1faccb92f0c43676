"""Evaluation on held-out subjects: per-joint MAE, overall mean, acc@t (max joint error < t).

acc@t at t = 0.1, 0.15, 0.2, 0.25, 0.3, 0.4 rad; TeachNet's curves over 0-0.4 rad
(:mod:`compliant_hand.vision.curves`) are in ``metrics(...)["curves"]``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from compliant_hand.vision import TEACHNET_JOINTS

THRESHOLDS = (0.1, 0.15, 0.2, 0.25, 0.3, 0.4)


def metrics(pred: np.ndarray, target: np.ndarray) -> dict:
    """Errors of (n, 22) predictions [rad]: per-joint MAE, mean, acc@t on the max joint error."""
    from compliant_hand.vision.curves import curves

    err = np.abs(np.asarray(pred, float) - np.asarray(target, float))
    worst = err.max(axis=1)
    return {
        "frames": int(len(err)),
        "per_joint_mae": {
            n: round(float(v), 5) for n, v in zip(TEACHNET_JOINTS, err.mean(axis=0), strict=True)
        },
        "mean": round(float(err.mean()), 5),
        "acc": {f"{t:g}": round(float(np.mean(worst < t)), 5) for t in THRESHOLDS},
        "mean_frame_error_acc": {
            f"{t:g}": round(float(np.mean(err.mean(axis=1) < t)), 5) for t in THRESHOLDS
        },
        "curves": curves(err),
    }


def evaluate_checkpoint(
    checkpoint: str | Path, images_u8: np.ndarray, joints: np.ndarray, extra_targets: dict | None = None
) -> dict:
    """Load ``checkpoint`` (safetensors) and compute :func:`metrics` on uint8 images.

    ``extra_targets``: name -> (n, 22) other labels of the same frames (e.g. the task-pose
    set's demonstrator poses); their metrics go to ``out[name]``.
    """
    import torch

    from compliant_hand.vision.teachnet import load_checkpoint
    from compliant_hand.vision.train import predict

    torch.set_num_threads(min(2, torch.get_num_threads()))
    net, meta = load_checkpoint(checkpoint)
    pred = predict(net, images_u8)
    out = metrics(pred, joints)
    for name, target in (extra_targets or {}).items():
        out[name] = metrics(pred, target)
    out["checkpoint"] = str(checkpoint)
    out["model"] = meta.get("model")
    return out


def format_table(results: dict[str, dict]) -> str:
    """A per-joint MAE / mean / acc@t text table, one column per result."""
    names = list(results)
    lines = [f"{'joint':<10}" + "".join(f"{n:>14}" for n in names)]
    for j in TEACHNET_JOINTS:
        lines.append(f"{j:<10}" + "".join(f"{results[n]['per_joint_mae'][j]:>14.4f}" for n in names))
    lines.append(f"{'mean':<10}" + "".join(f"{results[n]['mean']:>14.4f}" for n in names))
    for t in THRESHOLDS:
        k = f"{t:g}"
        lines.append(f"{'acc@' + k:<10}" + "".join(f"{results[n]['acc'][k]:>14.3f}" for n in names))
    return "\n".join(lines)
