"""Figure of the gains over an episode: K_s, K_d and v per finger (matplotlib, Agg)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from compliant_hand.io import atomic_write_bytes
from compliant_hand.results import EpisodeLog

FINGERS = ("WR", "TH", "FF", "MF", "RF", "LF")
ROWS = (
    ("stiffness", "K_s [N m/rad]", True),
    ("damping", "K_d [N m s/rad]", True),
    ("feedforward", "v [N m]", False),
)


def finger_of(joint_name: str) -> str:
    """``rh_FFJ3`` -> ``FF`` (the two letters before ``J``)."""
    base = joint_name.split("_")[-1]
    return base[: base.index("J")] if "J" in base else base


def gains_figure(log: EpisodeLog):
    """A 3 x n_fingers grid: rows K_s [N m/rad], K_d [N m s/rad], v [N m] against t [s].

    One line per joint of the finger; a matplotlib :class:`~matplotlib.figure.Figure`.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    a, names = log.arrays, log.meta["joint_names"]
    fingers = [f for f in FINGERS if any(finger_of(n) == f for n in names)]
    # fixed margins: matplotlib's constrained layout took half of the drawing time
    fig = Figure(figsize=(2.6 * len(fingers), 6.5), dpi=100)
    fig.subplots_adjust(left=0.075, right=0.99, bottom=0.08, top=0.9, wspace=0.55, hspace=0.15)
    axes = fig.subplots(len(ROWS), len(fingers), sharex=True, squeeze=False)
    t = a["t"]
    for c, finger in enumerate(fingers):
        idx = [i for i, n in enumerate(names) if finger_of(n) == finger]
        for r, (key, label, log_y) in enumerate(ROWS):
            ax = axes[r, c]
            for i in idx:
                ax.plot(t, a[key][:, i], lw=1.2, label=names[i].split("_")[-1])
            if log_y and np.all(a[key][:, idx] > 0):
                ax.set_yscale("log")
            if r == 0:
                ax.set_title(finger)
                ax.legend(fontsize=7, loc="best")
            if c == 0:
                ax.set_ylabel(label)
            if r == len(ROWS) - 1:
                ax.set_xlabel("t [s]")
            ax.grid(alpha=0.3)
    m = log.meta
    fig.suptitle(
        f"{m.get('task', {}).get('name', '?')} · {m.get('controller', '?')} · seed {m.get('seed', '?')}"
    )
    return fig


def write_gains_plot(log: EpisodeLog | str | Path, out: str | Path | None = None) -> Path:
    """Write the figure as PNG (default: ``<episode>_gains.png`` beside an episode file)."""
    path = None
    if isinstance(log, (str, Path)):
        path = Path(log)
        log = EpisodeLog.load(path)
    if out is None:
        if path is None:
            raise ValueError("out is required when log is not a file")
        out = path.with_name(path.stem + "_gains.png")
    buf = io.BytesIO()
    gains_figure(log).savefig(buf, format="png")
    return atomic_write_bytes(out, buf.getvalue())
