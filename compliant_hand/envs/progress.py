"""Task progress and fingertip forces, shared by the Gymnasium environments and the dataset export.

Needs neither Gymnasium nor h5py/pyarrow.

**Progress** ``P`` of an episode so far is one of the task's own metrics
(:func:`~compliant_hand.scenarios.success.task_metrics`, the same numbers the campaigns
report), evaluated on the samples logged so far:

=======  =============================================================  ====
kind     progress metric                                                unit
=======  =============================================================  ====
hold     ``hold_time``: time the object stays put after the release     s
door     the kind's headline metric (the door's opening angle)          rad
cap      the kind's headline metric (the cap's turn)                    rad
touch    ``min_contact_fraction``: worst finger's share of samples       1
         in contact after the settle time
=======  =============================================================  ====

The reward of a step is the change of ``P`` over that step, so an episode's return is
its final progress metric (rewards can be negative when the metric falls, e.g. a
contact fraction whose denominator grows). A kind without an entry here uses its
headline metric.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

#: The fingers in observation order (a missing finger reads 0 N).
FINGERS = ("TH", "FF", "MF", "RF", "LF")

#: kind -> the task metric used as progress (kinds not listed: their headline metric).
PROGRESS_METRICS = {"hold": "hold_time", "touch": "min_contact_fraction"}


def progress_metric(kind: str) -> str:
    """The name of the task metric that measures progress for success kind ``kind``."""
    from compliant_hand.scenarios.success import success_kind

    return PROGRESS_METRICS.get(kind) or success_kind(kind).headline


def progress(success: Mapping[str, Any], arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> dict:
    """``{"progress": P, "success": bool, "metric": name, "metrics": task metrics}`` of the samples so far."""
    from compliant_hand.scenarios.success import task_metrics

    if len(arrays["t"]) == 0:
        return {"progress": 0.0, "success": False, "metric": progress_metric(success["kind"]), "metrics": {}}
    m = task_metrics(success, arrays, meta.get("release_time"), meta)
    name = progress_metric(success["kind"])
    value = float(m.get(name, 0.0))
    return {
        "progress": value if np.isfinite(value) else 0.0,
        "success": bool(m.get("success", 0.0) >= 1.0),
        "metric": name,
        "metrics": m,
    }


def finger_forces(contacts: Sequence[Any], finger_bodies: Mapping[str, int]) -> np.ndarray:
    """Normal force on each fingertip link (:data:`FINGERS` order) summed over ``contacts`` [N] (5,)."""
    out = np.zeros(len(FINGERS))
    index = {body: i for i, f in enumerate(FINGERS) if (body := finger_bodies.get(f)) is not None}
    for c in contacts:
        i = index.get(c.body1_id)
        if i is not None:
            out[i] += max(0.0, float(c.normal_force))
    return out


def finger_forces_from_log(arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> np.ndarray:
    """Per logged sample, the normal force on each fingertip link [N] (T, 5), from the contact rows."""
    t = np.asarray(arrays["t"], float)
    out = np.zeros((len(t), len(FINGERS)))
    names = list(meta["body_names"])
    bodies = {f: names.index(b) for f, b in meta["finger_bodies"].items() if b in names}
    ct = np.asarray(arrays["contact_t"], float)
    if not ct.size:
        return out
    rows = np.searchsorted(t, ct)
    rows = np.clip(rows, 0, len(t) - 1)
    exact = np.isclose(t[rows], ct, rtol=0.0, atol=1e-9)
    body = np.asarray(arrays["contact_body"], int)
    force = np.maximum(0.0, np.asarray(arrays["contact_force"], float))
    for i, f in enumerate(FINGERS):
        if f in bodies:
            sel = exact & (body == bodies[f])
            np.add.at(out[:, i], rows[sel], force[sel])
    return out


def progress_series(
    success: Mapping[str, Any], arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]
) -> np.ndarray:
    """Progress after each logged sample (T,): :func:`progress` of every prefix of the log."""
    t = np.asarray(arrays["t"])
    n = len(t)
    ct = np.asarray(arrays["contact_t"])
    per_sample = {
        k for k, v in arrays.items() if np.ndim(v) >= 1 and len(v) == n and not k.startswith("contact_")
    }
    contact_keys = [k for k in arrays if k.startswith("contact_")]
    out = np.zeros(n)
    for i in range(n):
        prefix = {k: arrays[k][: i + 1] for k in per_sample}
        rows = ct <= t[i] + 1e-12
        prefix.update({k: np.asarray(arrays[k])[rows] for k in contact_keys})
        out[i] = progress(success, prefix, meta)["progress"]
    return out
