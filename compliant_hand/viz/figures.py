"""The seed's figures, rebuilt from episode logs (matplotlib, written as PNG).

Which figures a task gets follows its success kind (``log.meta["task"]["success"]["kind"]``,
see :mod:`compliant_hand.scenarios.success`), not its name: :data:`FIGURES` lists them per
kind (touch: contact points and forces; door: door angle; cap: contact points and gain
lines; hold: none). The seed's task of each kind (:data:`SEED_TASKS`) keeps the seed's file
name (``mouseContact.png``, ...); any other task of that kind gets ``{task}_{figure}.png``.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from compliant_hand.results import EpisodeLog, episode_path  # noqa: E402

#: Line colour of each controller.
COLOURS = {"adaptive": "tab:green", "fixed": "tab:orange", "position": "tab:red"}


def _logs(out: Path, episodes, task: str, source: str = "scripted") -> dict[str, list[EpisodeLog]]:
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


@dataclass(frozen=True)
class FigureSpec:
    """One figure drawn for every task of a success kind.

    Attributes:
        name: short name; the file is ``{task}_{name}.png`` (``seed_file`` for the kind's
            seed task, :data:`SEED_TASKS`).
        draw: ``draw(per_controller_logs, path)`` writes the PNG.
        seed_file: the seed's file name of this figure.
    """

    name: str
    draw: Callable[[dict[str, list[EpisodeLog]], Path], None] = field(repr=False)
    seed_file: str


#: The figures of each success kind (a kind missing here, like ``hold``, has none).
FIGURES: dict[str, tuple[FigureSpec, ...]] = {
    "touch": (
        FigureSpec("contacts", contact_figure, "mouseContact.png"),
        FigureSpec("force", force_figure, "mouseForce.png"),
    ),
    "door": (FigureSpec("door", door_figure, "doorRes.png"),),
    "cap": (
        FigureSpec("contacts", partial(contact_figure, planes=("xz",)), "capContacts.png"),
        FigureSpec("lines", cap_lines_figure, "capLines.png"),
    ),
}

#: The seed's task of each kind: its figures keep the seed's file names.
SEED_TASKS = {"touch": "touch_mouse", "door": "open_door", "cap": "turn_cap"}


def success_kind(out: Path, episodes, task: str, source: str = "scripted") -> str | None:
    """The success kind of ``task``: from its first episode's metadata, else from its scenario.

    Only the episode file's JSON header is read. None when neither says (a log without
    the kind, of a task that is no longer registered).
    """
    for t, controller, seed in episodes:
        if t != task:
            continue
        try:
            with np.load(episode_path(out, t, controller, seed, source), allow_pickle=False) as archive:
                header = json.loads(str(archive["header"]))
            kind = header["meta"]["task"]["success"]["kind"]
        except (OSError, ValueError, KeyError, TypeError):
            break
        return str(kind)
    from compliant_hand.exceptions import CompliantHandError
    from compliant_hand.scenarios import load_scenario

    try:
        return str(load_scenario(task).success["kind"])
    except (CompliantHandError, OSError, KeyError):
        return None


def figure_path(fig_dir: Path, task: str, kind: str, figure: FigureSpec) -> Path:
    """Where ``figure`` of ``task`` goes: the seed's name for the seed task, else ``{task}_{name}.png``."""
    name = figure.seed_file if SEED_TASKS.get(kind) == task else f"{task}_{figure.name}.png"
    return fig_dir / name


def write_figures(
    out: Path, episodes: Sequence[tuple[str, str, int]], source: str = "scripted"
) -> list[Path]:
    """Write the figures of every task in ``episodes`` (by its success kind); return the paths.

    ``episodes`` are ``(task, controller, seed)`` whose logs are at
    :func:`~compliant_hand.results.episode_path` under ``out``; the figures go to
    ``out/figures`` (``out/figures_SOURCE`` for another target source).
    """
    written = []
    fig_dir = out / ("figures" if source == "scripted" else f"figures_{source}")
    fig_dir.mkdir(parents=True, exist_ok=True)
    for task in dict.fromkeys(t for t, _, _ in episodes):  # each task once, in order
        kind = success_kind(out, episodes, task, source) or ""
        figures = FIGURES.get(kind, ())
        if not figures:
            continue
        per = _logs(out, episodes, task, source)
        for figure in figures:
            path = figure_path(fig_dir, task, kind, figure)
            figure.draw(per, path)
            written.append(path)
    return written
