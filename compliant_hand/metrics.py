"""Task metrics as pure functions of logged arrays (SI units; forces in N, lengths in m)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def tracking_rms(q: npt.ArrayLike, q_des: npt.ArrayLike, mask: npt.ArrayLike | None = None) -> float:
    """Root-mean-square joint tracking error over time and the selected joints [rad].

    Args:
        q: measured joints (T, nv).
        q_des: targets (T, nv).
        mask: boolean (nv,) selecting joints (default all).
    """
    err = np.asarray(q, float) - np.asarray(q_des, float)
    if mask is not None:
        err = err[:, np.asarray(mask, bool)]
    return float(np.sqrt(np.mean(err**2))) if err.size else 0.0


def total_normal_force(normal_forces: npt.ArrayLike) -> float:
    """Sum of the normal forces of a set of contacts [N] (a resting box of mass m gives m g)."""
    return float(np.sum(np.asarray(normal_forces, float)))


def force_statistics(normal_forces: npt.ArrayLike) -> tuple[float, float]:
    """(max, mean) of per-contact normal forces over all contact samples [N]; (0, 0) without contact."""
    f = np.asarray(normal_forces, float)
    if f.size == 0:
        return 0.0, 0.0
    return float(f.max()), float(f.mean())


def contact_dispersion(points: npt.ArrayLike, regions: npt.ArrayLike) -> float:
    """Mean over finger regions of the RMS distance of the contact points to their centroid [m].

    Args:
        points: contact positions (K, 3) (e.g. in the object's frame).
        regions: region label per point (K,) (e.g. the hand body id).
    """
    points = np.asarray(points, float).reshape(-1, 3)
    regions = np.asarray(regions)
    spreads = []
    for label in np.unique(regions):
        p = points[regions == label]
        spreads.append(np.sqrt(np.mean(np.sum((p - p.mean(axis=0)) ** 2, axis=1))))
    return float(np.mean(spreads)) if spreads else 0.0


def slip_events(
    times: npt.ArrayLike, points: npt.ArrayLike, regions: npt.ArrayLike, threshold: float, window: float
) -> int:
    """Count slip events on the object's surface.

    A slip event is a region's contact point moving more than ``threshold`` [m] on the
    object within ``window`` [s] while the region stays in contact.

    Per region the samples are taken in time order; a region's per-time contact point is the
    mean of its contacts at that time. After an event the reference point restarts, so a
    continuous slide of length L counts about L / threshold events.
    """
    times = np.asarray(times, float)
    points = np.asarray(points, float).reshape(-1, 3)
    regions = np.asarray(regions)
    events = 0
    for label in np.unique(regions):
        sel = regions == label
        t_r, p_r = times[sel], points[sel]
        uniq = np.unique(t_r)
        centres = np.array([p_r[t_r == t].mean(axis=0) for t in uniq])
        ref_t, ref_p = None, None
        prev_t = None
        for t, p in zip(uniq, centres, strict=True):
            if prev_t is None or t - prev_t > window:  # contact (re)starts
                ref_t, ref_p = t, p
            elif np.linalg.norm(p - ref_p) > threshold:
                events += 1
                ref_t, ref_p = t, p
            elif t - ref_t > window:
                ref_t, ref_p = t, p
            prev_t = t
    return events


def hold_time(times: npt.ArrayLike, positions: npt.ArrayLike, t_release: float, max_slip: float) -> float:
    """Time the object stays within ``max_slip`` [m] of where it was at ``t_release`` [s].

    Returns the time from release to the first sample beyond ``max_slip`` (or to the end).
    """
    times = np.asarray(times, float)
    positions = np.asarray(positions, float)
    after = times >= t_release
    if not after.any():
        return 0.0
    t, p = times[after], positions[after]
    moved = np.linalg.norm(p - p[0], axis=1) > max_slip
    end = t[np.argmax(moved)] if moved.any() else t[-1]
    return float(end - t[0])


def moving_average(x: npt.ArrayLike, window: int) -> np.ndarray:
    """Centred moving average over ``window`` samples (edges: the mean of the samples present)."""
    x = np.asarray(x, float)
    window = max(1, int(window))
    if x.size == 0 or window == 1:
        return x.copy()
    kernel = np.ones(window)
    num = np.convolve(x, kernel, mode="same")
    den = np.convolve(np.ones_like(x), kernel, mode="same")
    return num / den


def velocity_reversals(times: npt.ArrayLike, x: npt.ArrayLike, min_speed: float, smooth: int = 5) -> int:
    """How often the velocity of ``x`` changes sign while moving faster than ``min_speed``.

    The velocity is the finite difference of ``x`` smoothed over ``smooth`` samples; samples
    slower than ``min_speed`` (a dead band, e.g. 0.05 rad/s) are skipped, so a motion that
    stops and goes on in the same direction is not a reversal. A smooth opening has 0.
    """
    t, x = np.asarray(times, float), np.asarray(x, float)
    if t.size < 3:
        return 0
    v = moving_average(np.gradient(x, t), smooth)
    signs = np.sign(v[np.abs(v) > min_speed])
    return int(np.count_nonzero(signs[1:] != signs[:-1])) if signs.size else 0


def rms_jerk(times: npt.ArrayLike, x: npt.ArrayLike, smooth: int = 5) -> float:
    """RMS of the third time derivative of ``x`` (smoothed over ``smooth`` samples at each step).

    The few samples at each end, where the differences are one-sided, are left out.
    """
    t, x = np.asarray(times, float), np.asarray(x, float)
    if t.size < 4:
        return 0.0
    d = x
    for _ in range(3):
        d = moving_average(np.gradient(d, t, edge_order=2), smooth)
    trim = 3 * (1 + max(1, int(smooth)) // 2)  # one-sided differences at the ends: left out
    inner = d[trim:-trim] if d.size > 2 * trim + 1 else d
    return float(np.sqrt(np.mean(inner**2)))


def high_frequency_rms(x: npt.ArrayLike, window: int) -> float:
    """RMS of ``x`` minus its ``window``-sample moving average: the oscillation on top of the trend."""
    x = np.asarray(x, float)
    if x.size == 0:
        return 0.0
    return float(np.sqrt(np.mean((x - moving_average(x, window)) ** 2)))


def short_breaks(in_contact: npt.ArrayLike, max_gap: int) -> int:
    """Contact chatter: breaks of a contact that re-form within ``max_gap`` samples.

    Args:
        in_contact: (T,) or (T, K) booleans, one column per contact region, per step.
        max_gap: a break of at most this many samples followed by re-contact counts.
    """
    c = np.asarray(in_contact, bool)
    if c.ndim == 1:
        c = c[:, None]
    count = 0
    for col in c.T:
        edges = np.diff(col.astype(int))
        breaks, makes = np.flatnonzero(edges == -1), np.flatnonzero(edges == 1)
        for b in breaks:
            later = makes[makes > b]
            if later.size and later[0] - b <= max_gap:
                count += 1
    return count


def fraction_in_contact(times: npt.ArrayLike, contact_times: npt.ArrayLike, t_start: float) -> float:
    """Fraction of the logged samples at or after ``t_start`` that have a contact row.

    Args:
        times: the logged sample times (T,) [s].
        contact_times: the times of the contact rows of one region (any number per sample) [s].
        t_start: start of the window [s].
    """
    t = np.asarray(times, float)
    n = int(np.sum(t >= t_start - 1e-9))
    if n == 0:
        return 0.0
    ct = np.asarray(contact_times, float)
    hit = np.unique(ct[ct >= t_start - 1e-9])
    return float(min(1.0, hit.size / n))
