"""Success kinds: what a scenario's ``success:`` block means, in one place.

Each :class:`SuccessKind` names the keys its YAML block takes, the function that turns an
episode's logged arrays into the task's metrics (always including ``success``, 1.0 or
0.0), the headline metric the reports show for it and that metric's unit. The scenario
loader validates against :data:`SUCCESS_KINDS`, the episode loop calls
:func:`task_metrics`, the campaign summaries and the figures read the headline from here.

To add a kind, write its metrics function and register a :class:`SuccessKind`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from compliant_hand import metrics

#: ``fn(success_block, arrays, release_time, meta) -> {metric: value}``
MetricsFn = Callable[[Mapping[str, Any], Mapping[str, np.ndarray], float | None, Mapping[str, Any]], dict]


@dataclass(frozen=True)
class SuccessKind:
    """One success criterion.

    Attributes:
        name: the ``kind:`` value in the scenario file.
        keys: every key its ``success:`` block must hold (``kind`` included).
        metrics: computes the task metrics and ``success`` from an episode's arrays.
        headline: the metric reports show for this kind.
        unit: the headline's display unit.
        scale: factor from the metric's SI value to the display unit (1000 for m -> mm).
        extra: further metrics the reports list after the headline.
    """

    name: str
    keys: frozenset[str]
    metrics: MetricsFn
    headline: str
    unit: str
    scale: float = 1.0
    extra: tuple[str, ...] = ()

    def format(self, value: float | None, precision: str = ".3g") -> str:
        """The headline value in its display unit, e.g. ``"2.35 s"`` (``"-"`` when missing)."""
        if value is None or not np.isfinite(value):
            return "-"
        return f"{value * self.scale:{precision}} {self.unit}".rstrip()


def finger_object_rows(arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any], finger: str) -> np.ndarray:
    """Mask of the contact rows where any link of ``finger`` touches an object."""
    regions = list(meta.get("contact_regions", ()))
    if finger not in regions or "contact_region" not in arrays:
        return np.zeros(arrays["contact_t"].shape, dtype=bool)
    return (arrays["contact_region"] == regions.index(finger)) & (arrays["contact_on_object"] == 1)


def _hold(success, arrays, release_t, meta) -> dict:
    """Object held after the support goes: hold time, and the named fingers on it during the hold.

    ``hold_time``: from the start of the release (the support starts going) until the
    object first moves more than ``max_slip`` from where it was then. Before the release:
    ``object_shift_before_release``, the largest horizontal (⊥ gravity) displacement (the
    object dragged across its support), and ``object_lift_before_release``, the largest
    rise (a squeeze that lifts it into the palm) [m]. ``contact_fraction_F``:
    the fraction of the logged samples from the release on where finger F touches the
    object. Success needs both: ``hold_time >= min_hold_time`` and every named finger in
    contact for ``>= min_contact_fraction`` of the hold.
    """
    t = arrays["t"]
    pos = arrays["objects"][:, 0, :3]
    start = release_t if release_t is not None else 0.0
    held = metrics.hold_time(t, pos, start, success["max_slip"])
    out: dict[str, float] = {"hold_time": held}
    before = t < start
    up = -np.asarray(meta.get("gravity", (0.0, 0.0, -1.0)), float)
    up = up / np.linalg.norm(up) if np.linalg.norm(up) > 0 else np.array([0.0, 0.0, 1.0])
    moved = pos[before] - pos[0] if before.any() else np.zeros((1, 3))
    lift = moved @ up
    out["object_shift_before_release"] = float(np.max(np.linalg.norm(moved - np.outer(lift, up), axis=1)))
    out["object_lift_before_release"] = float(np.max(lift))
    fractions = []
    for finger in success["fingers"]:
        rows = finger_object_rows(arrays, meta, finger)
        fractions.append(metrics.fraction_in_contact(t, arrays["contact_t"][rows], start))
        out[f"contact_fraction_{finger}"] = fractions[-1]
    out["min_contact_fraction"] = float(min(fractions)) if fractions else 1.0
    out["success"] = float(
        held >= success["min_hold_time"] and out["min_contact_fraction"] >= success["min_contact_fraction"]
    )
    return out


def _joint_angle(prefix: str, progress: str) -> MetricsFn:
    def fn(success, arrays, release_t, meta) -> dict:
        t, angle = arrays["t"], arrays["task_joint"]
        start = success["phase_start"]
        phase = t >= start
        out = {f"{prefix}_max": float(np.max(np.abs(angle))), f"{prefix}_final": float(angle[-1])}
        out[f"{prefix}_before_phase"] = float(np.max(np.abs(angle[~phase]))) if (~phase).any() else 0.0
        if phase.any():
            a0 = angle[phase][0]
            out[progress] = float(np.max(np.abs(angle[phase] - a0)))
            out[f"{prefix}_reversals"] = float(metrics.velocity_reversals(t[phase], angle[phase], 0.05))
            out[f"{prefix}_jerk_rms"] = metrics.rms_jerk(t[phase], angle[phase])
        else:
            out[progress] = out[f"{prefix}_reversals"] = out[f"{prefix}_jerk_rms"] = 0.0
        out["success"] = float(out[progress] >= success["min_angle"])
        return out

    fn.__doc__ = (
        f"Rotation of the scene joint during its phase ({progress}: the largest |angle − angle at "
        f"phase_start| from phase_start on) [rad], the angle before the phase ({prefix}_before_phase), "
        f"smoothness in the phase ({prefix}_reversals: velocity sign changes above 0.05 rad/s; "
        f"{prefix}_jerk_rms [rad/s^3]), the largest |angle| and the final angle."
    )
    return fn


def _touch(success, arrays, release_t, meta) -> dict:
    """Fingertips resting on a surface: contact dispersion, slip events, contact fractions.

    Only contacts with the objects count (the distal link of each named finger for the
    fractions), from ``settle_time`` on.
    """
    t = arrays["t"]
    sel = arrays["contact_t"] >= success["settle_time"]
    if "contact_on_object" in arrays:
        sel &= arrays["contact_on_object"] == 1
    pts, bodies = arrays["contact_pos_obj"][sel], arrays["contact_body"][sel]
    ct = arrays["contact_t"][sel]
    out: dict[str, float] = {
        "contact_dispersion": metrics.contact_dispersion(pts, bodies),
        "slip_events": float(
            metrics.slip_events(ct, pts, bodies, success["slip_threshold"], success["slip_window"])
        ),
    }
    names = meta["body_names"]
    finger_bodies = meta["finger_bodies"]
    n_samples = max(1, int(np.sum(t >= success["settle_time"])))
    fractions = []
    for finger in success["fingers"]:
        body = finger_bodies[finger]
        hit = {tc for tc, b in zip(ct, bodies, strict=True) if names[int(b)] == body}
        fractions.append(len(hit) / n_samples)
        out[f"contact_fraction_{finger}"] = fractions[-1]
    out["min_contact_fraction"] = float(min(fractions)) if fractions else 0.0
    out["success"] = float(out["min_contact_fraction"] >= success["min_contact_fraction"])
    return out


#: The registered success kinds by name.
SUCCESS_KINDS: dict[str, SuccessKind] = {
    k.name: k
    for k in (
        SuccessKind(
            "hold",
            frozenset({"kind", "object", "min_hold_time", "max_slip", "fingers", "min_contact_fraction"}),
            _hold,
            "hold_time",
            "s",
            extra=("min_contact_fraction",),
        ),
        SuccessKind(
            "door",
            frozenset({"kind", "joint", "min_angle", "phase_start"}),
            _joint_angle("door_angle", "door_opening"),
            "door_opening",
            "rad",
            extra=("door_angle_reversals", "door_angle_jerk_rms"),
        ),
        SuccessKind(
            "cap",
            frozenset({"kind", "joint", "min_angle", "phase_start"}),
            _joint_angle("cap_angle", "cap_turn"),
            "cap_turn",
            "rad",
            extra=("cap_angle_before_phase",),
        ),
        SuccessKind(
            "touch",
            frozenset(
                {
                    "kind",
                    "surface",
                    "fingers",
                    "settle_time",
                    "min_contact_fraction",
                    "slip_threshold",
                    "slip_window",
                }
            ),
            _touch,
            "contact_dispersion",
            "mm",
            scale=1000.0,
            extra=("slip_events",),
        ),
    )
}


def success_kind(name: str) -> SuccessKind:
    """The registered kind ``name`` (raises :class:`~compliant_hand.exceptions.UnknownNameError`)."""
    from compliant_hand.exceptions import UnknownNameError

    try:
        return SUCCESS_KINDS[name]
    except (KeyError, TypeError):
        raise UnknownNameError("success kind", str(name), list(SUCCESS_KINDS)) from None


def task_metrics(
    success: Mapping[str, Any],
    arrays: Mapping[str, np.ndarray],
    release_t: float | None,
    meta: Mapping[str, Any],
) -> dict[str, float]:
    """The scenario-specific metrics and the ``success`` flag (1.0 or 0.0) of one episode."""
    return success_kind(success["kind"]).metrics(success, arrays, release_t, meta)
