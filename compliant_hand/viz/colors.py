"""Colours and sizes of the viewer: fixed colormaps, gain scales, force colours, arrow lengths.

Pure numpy (no meshcat, no MuJoCo), so tests and figures can compare numbers:

* :func:`colormap`: 17-sample tables of matplotlib's ``viridis``, ``coolwarm`` and
  ``inferno``, linearly interpolated.
* :class:`GainScale` / :data:`GAIN_SCALES` / :func:`gain_scale`: the FIXED range and map of
  each gain (stiffness K_s, damping K_d, feedforward v); never rescaled to the data, so
  a colour means the same value in every frame and every episode.
* :func:`force_color`, :func:`arrow_length`: contact forces [N] to colour and arrow length [m].
* :func:`rgb_to_hex`, :func:`quantise`: what is sent to meshcat.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np

from compliant_hand.exceptions import InvalidParameterError

#: The gains a link can be coloured by (fields of a ControlOutput).
QUANTITIES = ("stiffness", "damping", "feedforward")
#: [N]: top of the force colormap.
FORCE_MAX_N = 5.0
#: [m/N]: arrow length per newton.
ARROW_M_PER_N = 0.01
#: [m]: longest arrow drawn.
ARROW_MAX_M = 0.06
#: Colours are quantised to this many levels before sending (live viewer).
COLOR_LEVELS = 256

# 17 evenly spaced samples of matplotlib's maps (RGB in [0, 1]); linear interpolation between.
_CMAPS = {
    "viridis": [
        [0.267, 0.0049, 0.3294],
        [0.2823, 0.095, 0.4173],
        [0.2788, 0.1755, 0.4834],
        [0.259, 0.2515, 0.5247],
        [0.2297, 0.3224, 0.5457],
        [0.1994, 0.3876, 0.5546],
        [0.1727, 0.4488, 0.5579],
        [0.149, 0.5081, 0.5572],
        [0.1276, 0.5669, 0.5506],
        [0.1206, 0.6258, 0.5335],
        [0.1579, 0.6838, 0.5017],
        [0.2461, 0.7389, 0.452],
        [0.3692, 0.7889, 0.3829],
        [0.516, 0.8312, 0.2943],
        [0.6785, 0.8637, 0.1895],
        [0.8456, 0.8873, 0.0997],
        [0.9932, 0.9062, 0.1439],
    ],
    "coolwarm": [
        [0.2298, 0.2987, 0.7537],
        [0.3042, 0.4069, 0.8453],
        [0.3837, 0.5102, 0.9178],
        [0.4677, 0.6056, 0.9685],
        [0.5543, 0.6901, 0.9955],
        [0.6408, 0.7608, 0.9978],
        [0.724, 0.8149, 0.9757],
        [0.8006, 0.8504, 0.93],
        [0.8674, 0.8644, 0.8626],
        [0.9256, 0.8255, 0.7711],
        [0.9595, 0.767, 0.6741],
        [0.9697, 0.6905, 0.5751],
        [0.9567, 0.598, 0.4773],
        [0.9214, 0.4914, 0.3834],
        [0.8654, 0.3711, 0.2958],
        [0.7906, 0.2314, 0.2162],
        [0.7057, 0.0156, 0.1502],
    ],
    "inferno": [
        [0.0015, 0.0005, 0.0139],
        [0.0423, 0.0281, 0.1411],
        [0.1293, 0.0473, 0.2908],
        [0.2383, 0.0366, 0.3964],
        [0.3415, 0.0623, 0.4294],
        [0.4412, 0.0993, 0.4316],
        [0.5409, 0.1347, 0.4151],
        [0.6401, 0.1714, 0.3811],
        [0.7357, 0.2159, 0.3302],
        [0.8224, 0.2752, 0.2661],
        [0.8943, 0.3534, 0.1936],
        [0.947, 0.4492, 0.1153],
        [0.9784, 0.5579, 0.0349],
        [0.9879, 0.6753, 0.0653],
        [0.9746, 0.7977, 0.2063],
        [0.9476, 0.9174, 0.4107],
        [0.9884, 0.9984, 0.6449],
    ],
}
#: RGB in [0, 1] of hand links without a joint (the forearm).
NEUTRAL_RGB = (0.55, 0.55, 0.58)


def colormap(x: np.ndarray | float, name: str = "viridis") -> np.ndarray:
    """RGB in [0, 1] of the normalised values ``x`` (clipped to [0, 1]); shape ``x.shape + (3,)``."""
    table = np.asarray(_CMAPS[name])
    x = np.clip(np.nan_to_num(np.asarray(x, dtype=float), nan=0.0), 0.0, 1.0)
    pos = x * (len(table) - 1)
    lo = np.floor(pos).astype(int).clip(0, len(table) - 2)
    frac = (pos - lo)[..., None]
    return table[lo] * (1.0 - frac) + table[lo + 1] * frac


@dataclass(frozen=True)
class GainScale:
    """A fixed mapping from a gain value to a colour.

    Attributes:
        quantity: ``stiffness``, ``damping`` or ``feedforward``.
        vmin, vmax: the values at the two ends of the colormap (clipped outside).
        log: map ``log10(value)`` linearly (values ≤ 0 take the bottom colour).
        cmap: one of ``viridis``, ``coolwarm``, ``inferno``.
        unit: SI unit, for the legend.
        symbol: short name, for the legend.
    """

    quantity: str
    vmin: float
    vmax: float
    log: bool
    cmap: str
    unit: str
    symbol: str

    def normalise(self, values) -> np.ndarray:
        """Values (in :attr:`unit`) mapped to [0, 1] (clipped)."""
        v = np.asarray(values, dtype=float)
        if self.log:
            with np.errstate(divide="ignore", invalid="ignore"):
                lv = np.log10(np.where(v > 0, v, self.vmin))
            x = (lv - np.log10(self.vmin)) / (np.log10(self.vmax) - np.log10(self.vmin))
        else:
            x = (v - self.vmin) / (self.vmax - self.vmin)
        return np.clip(np.nan_to_num(x, nan=0.0), 0.0, 1.0)

    def colors(self, values) -> np.ndarray:
        """RGB in [0, 1] for each value (in :attr:`unit`); shape ``values.shape + (3,)``."""
        return colormap(self.normalise(values), self.cmap)

    def ticks(self, n: int = 3) -> list[float]:
        """``n`` legend tick values from vmin to vmax (geometric spacing for a log scale)."""
        if self.log:
            return list(np.geomspace(self.vmin, self.vmax, n))
        return list(np.linspace(self.vmin, self.vmax, n))

    def label(self) -> str:
        """Legend title, e.g. ``stiffness K_s [N m/rad], log scale``."""
        return f"{self.quantity} {self.symbol} [{self.unit}]" + (", log scale" if self.log else "")


#: The fixed ranges. Stiffness: the adaptive controller starts the fingers near 0.2-0.6 and
#: the wrist near 6-12 N m/rad, bounded by K_max ≤ 40 (fingers) -> 0.1..30 on a log scale.
GAIN_SCALES: dict[str, GainScale] = {
    "stiffness": GainScale("stiffness", 0.1, 30.0, True, "viridis", "N m/rad", "K_s"),
    "damping": GainScale("damping", 0.003, 3.0, True, "viridis", "N m s/rad", "K_d"),
    "feedforward": GainScale("feedforward", -0.05, 0.05, False, "coolwarm", "N m", "v"),
}


def gain_scale(quantity: str) -> GainScale:
    """The fixed :class:`GainScale` of ``quantity``."""
    if quantity not in GAIN_SCALES:
        raise InvalidParameterError(f"quantity must be one of {QUANTITIES}, got {quantity!r}")
    return GAIN_SCALES[quantity]


def force_color(force_n) -> np.ndarray:
    """RGB of contact-force magnitudes [N] on the fixed inferno map over [0, FORCE_MAX_N]."""
    x = np.clip(np.asarray(force_n, dtype=float) / FORCE_MAX_N, 0.0, 1.0)
    return colormap(0.25 + 0.75 * x, "inferno")  # skip the near-black bottom of inferno


def arrow_length(force_n) -> np.ndarray:
    """Arrow length [m] of a force magnitude [N]."""
    return np.minimum(np.abs(np.asarray(force_n, dtype=float)) * ARROW_M_PER_N, ARROW_MAX_M)


def rgb_to_hex(rgb) -> int:
    """0xRRGGBB of an RGB triple in [0, 1]."""
    r, g, b = (int(round(float(np.clip(c, 0, 1)) * 255)) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def quantise(rgb) -> tuple[float, float, float]:
    """RGB rounded to :data:`COLOR_LEVELS` levels (what the live viewer sends)."""
    q = np.round(np.clip(np.asarray(rgb, dtype=float), 0, 1) * (COLOR_LEVELS - 1)) / (COLOR_LEVELS - 1)
    return cast("tuple[float, float, float]", tuple(float(c) for c in q[:3]))
