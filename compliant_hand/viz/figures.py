"""The seed's figures, rebuilt from episode logs (matplotlib, written as PNG)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from compliant_hand.rollout import EpisodeLog  # noqa: E402

COLOURS = {"adaptive": "tab:green", "fixed": "tab:orange", "position": "tab:red"}


def _logs(out: Path, episodes, task: str, source: str = "scripted") -> dict[str, list[EpisodeLog]]:
    from compliant_hand.experiment import episode_path

    per: dict[str, list[EpisodeLog]] = {}
    for t, c, s in episodes:
        if t == task:
            per.setdefault(c, []).append(EpisodeLog.load(episode_path(out, t, c, s, source)))
    return per


def _pca(x: np.ndarray, k: int) -> np.ndarray:
    x = x - x.mean(axis=0)
    _, _, vt = np.linalg.svd(x, full_matrices=False)
    return x @ vt[:k].T


def door_figure(per: dict[str, list[EpisodeLog]], path: Path) -> None:
    """doorRes: door angle vs time per controller, and the demonstrated joints reduced to 1-D."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for c, logs in per.items():
        for i, log in enumerate(logs):
            ax1.plot(
                log.arrays["t"],
                log.arrays["task_joint"],
                color=COLOURS.get(c),
                alpha=0.6,
                label=c if i == 0 else None,
            )
    log = next(iter(per.values()))[0]
    ref = _pca(log.arrays["q_ref"], 1)[:, 0]
    ax2.plot(log.arrays["t"], (ref - ref.min()) / max(np.ptp(ref), 1e-9), color="k")
    ax1.set_ylabel("door angle [rad]")
    ax1.legend()
    ax2.set_ylabel("reference joints, PC1 (norm.)")
    ax2.set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def contact_figure(per: dict[str, list[EpisodeLog]], path: Path, *, planes=("xz", "yz")) -> None:
    """MouseContact / capContacts: contact points (object frame) in 3-D and projected, per controller."""
    axes_idx = {"x": 0, "y": 1, "z": 2}
    controllers = list(per)
    fig = plt.figure(figsize=(4 * len(controllers), 4 + 3 * len(planes)))
    for j, c in enumerate(controllers):
        pts = (
            np.concatenate([log.arrays["contact_pos_obj"] for log in per[c]]) if per[c] else np.zeros((0, 3))
        )
        bodies = np.concatenate([log.arrays["contact_body"] for log in per[c]]) if per[c] else np.zeros(0)
        ax = fig.add_subplot(1 + len(planes), len(controllers), j + 1, projection="3d")
        ax.scatter(pts[:, 0] * 1000, pts[:, 1] * 1000, pts[:, 2] * 1000, c=bodies, s=3, cmap="tab10")
        ax.set_title(c)
        for k, plane in enumerate(planes):
            a, b = axes_idx[plane[0]], axes_idx[plane[1]]
            ax2 = fig.add_subplot(1 + len(planes), len(controllers), (k + 1) * len(controllers) + j + 1)
            ax2.scatter(pts[:, a] * 1000, pts[:, b] * 1000, c=bodies, s=3, cmap="tab10")
            ax2.set_xlabel(f"{plane[0]} [mm]")
            ax2.set_ylabel(f"{plane[1]} [mm]")
            ax2.set_aspect("equal", adjustable="datalim")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def force_figure(per: dict[str, list[EpisodeLog]], path: Path) -> None:
    """mouseForce: max and mean contact force per controller (mean ± std over trials)."""
    controllers = list(per)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    width = 0.38
    for k, key in enumerate(("max_contact_force", "mean_contact_force")):
        vals = [[log.metrics[key] for log in per[c]] for c in controllers]
        ax.bar(
            np.arange(len(controllers)) + (k - 0.5) * width,
            [np.mean(v) for v in vals],
            width,
            yerr=[np.std(v) for v in vals],
            label=key.split("_")[0],
            capsize=3,
        )
    ax.set_xticks(range(len(controllers)), controllers)
    ax.set_ylabel("contact force [N]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def cap_lines_figure(per: dict[str, list[EpisodeLog]], path: Path) -> None:
    """capLines: first two PCA components of stiffness and feedforward, reference vs real joints.

    Uses the adaptive controller's first episode (the others when it is absent).
    """
    logs = per.get("adaptive") or next(iter(per.values()))
    log = logs[0]
    a = log.arrays
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for comp, ax in enumerate(axes):
        for key, style in (("stiffness", "-"), ("feedforward", "--")):
            ax.plot(a["t"], _pca(a[key], 2)[:, comp], style, label=f"{key} PC{comp + 1}")
        joint_pca_basis = a["q_ref"] - a["q_ref"].mean(axis=0)
        _, _, vt = np.linalg.svd(joint_pca_basis, full_matrices=False)
        ax.plot(a["t"], (a["q_ref"] - a["q_ref"].mean(axis=0)) @ vt[comp], "k:", label="reference joints")
        ax.plot(a["t"], (a["q"] - a["q_ref"].mean(axis=0)) @ vt[comp], "k-", alpha=0.4, label="real joints")
        ax.set_ylabel(f"PC{comp + 1}")
        ax.legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_figures(
    out: Path, episodes: Sequence[tuple[str, str, int]], source: str = "scripted"
) -> list[Path]:
    """Write every figure whose task is part of ``episodes``; return the paths."""
    written = []
    fig_dir = out / ("figures" if source == "scripted" else f"figures_{source}")
    fig_dir.mkdir(parents=True, exist_ok=True)
    tasks = {t for t, _, _ in episodes}
    if "touch_mouse" in tasks:
        per = _logs(out, episodes, "touch_mouse", source)
        contact_figure(per, fig_dir / "mouseContact.png")
        force_figure(per, fig_dir / "mouseForce.png")
        written += [fig_dir / "mouseContact.png", fig_dir / "mouseForce.png"]
    if "open_door" in tasks:
        door_figure(_logs(out, episodes, "open_door", source), fig_dir / "doorRes.png")
        written.append(fig_dir / "doorRes.png")
    if "turn_cap" in tasks:
        per = _logs(out, episodes, "turn_cap", source)
        contact_figure(per, fig_dir / "capContacts.png", planes=("xz",))
        cap_lines_figure(per, fig_dir / "capLines.png")
        written += [fig_dir / "capContacts.png", fig_dir / "capLines.png"]
    return written
