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
