"""TeachNet's evaluation curves: max-error and mean-error accuracy over 0-0.4 rad, per-joint bars.

TeachNet (Li et al., ICRA 2019) reports the fraction of frames whose *maximum* joint
error is below a threshold, swept over 0-0.4 rad, the same for the per-frame *mean*
joint error, and per-joint mean absolute errors as bars. :func:`curves` computes them
(JSON-ready) and :func:`plot` draws the three PNGs (matplotlib, Agg backend).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from compliant_hand.vision import TEACHNET_JOINTS

CURVE_THRESHOLDS = tuple(float(t) for t in np.round(np.linspace(0.0, 0.4, 41), 3))


def curves(err: np.ndarray) -> dict:
    """``max_error`` and ``mean_error`` curves of an (n, 22) |error| array [rad]."""
    err = np.abs(np.asarray(err, float))
    worst, mean = err.max(axis=1), err.mean(axis=1)
    return {
        "thresholds": list(CURVE_THRESHOLDS),
        "max_error": [round(float(np.mean(worst < t)), 5) for t in CURVE_THRESHOLDS],
        "mean_error": [round(float(np.mean(mean < t)), 5) for t in CURVE_THRESHOLDS],
    }


def plot(results: dict[str, dict], prefix: str | Path, title: str = "") -> list[Path]:
    """Write ``PREFIX_max_error.png``, ``PREFIX_mean_error.png``, ``PREFIX_per_joint.png``.

    ``results``: label -> metrics of :func:`compliant_hand.vision.evaluate.metrics`.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prefix = Path(prefix)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    paths = []
    for key, what in (("max_error", "maximum"), ("mean_error", "mean")):
        fig, ax = plt.subplots(figsize=(5, 3.6))
        for label, m in results.items():
            c = m["curves"]
            ax.plot(c["thresholds"], c[key], label=f"{label} (mean {m['mean']:.3f} rad)")
        ax.set_xlabel(f"threshold on the {what} joint error [rad]")
        ax.set_ylabel("fraction of frames")
        ax.set_xlim(0, 0.4)
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
        paths.append(_finish(plt, fig, ax, title, prefix.parent / f"{prefix.name}_{key}.png"))
    fig, ax = plt.subplots(figsize=(9, 3.4))
    x = np.arange(len(TEACHNET_JOINTS))
    w = 0.8 / max(1, len(results))
    for i, (label, m) in enumerate(results.items()):
        ax.bar(
            x + (i - (len(results) - 1) / 2) * w,
            [m["per_joint_mae"][j] for j in TEACHNET_JOINTS],
            w,
            label=label,
        )
    ax.set_xticks(x, [j.replace("rh_", "") for j in TEACHNET_JOINTS], rotation=60, fontsize=7)
    ax.set_ylabel("mean |error| [rad]")
    ax.grid(alpha=0.3, axis="y")
    paths.append(_finish(plt, fig, ax, title, prefix.parent / f"{prefix.name}_per_joint.png"))
    return paths


def _finish(plt, fig, ax, title: str, path: Path) -> Path:
    """Legend and title, then write ``path`` and close the figure."""
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
