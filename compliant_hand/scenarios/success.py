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


def _hold(success, arrays, release_t, meta) -> dict:
    """Object held after the support goes: hold time and contact with the hand at the end."""
    t = arrays["t"]
    pos = arrays["objects"][:, 0, :3]
    held = metrics.hold_time(t, pos, release_t if release_t is not None else 0.0, success["max_slip"])
    # holding also needs contact with the hand at the end (not resting on something else)
    touching = arrays["contact_t"].size and arrays["contact_t"].max() >= t[-1] - 0.05
    return {
        "hold_time": held,
        "success": float(held >= success["min_hold_time"] and bool(touching)),
    }


def _joint_angle(prefix: str) -> MetricsFn:
    def fn(success, arrays, release_t, meta) -> dict:
        angle = arrays["task_joint"]
        out = {f"{prefix}_max": float(np.max(np.abs(angle))), f"{prefix}_final": float(angle[-1])}
        out["success"] = float(out[f"{prefix}_max"] >= success["min_angle"])
        return out

    fn.__doc__ = f"Largest |angle| of the scene joint ({prefix}_max) and its final value [rad]."
    return fn


def _touch(success, arrays, release_t, meta) -> dict:
    """Fingertips resting on a surface: contact dispersion, slip events, contact fractions."""
    t = arrays["t"]
    sel = arrays["contact_t"] >= success["settle_time"]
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
            "hold", frozenset({"kind", "object", "min_hold_time", "max_slip"}), _hold, "hold_time", "s"
        ),
        SuccessKind(
            "door",
            frozenset({"kind", "joint", "min_angle"}),
            _joint_angle("door_angle"),
            "door_angle_max",
            "rad",
        ),
        SuccessKind(
            "cap",
            frozenset({"kind", "joint", "min_angle"}),
            _joint_angle("cap_angle"),
            "cap_angle_max",
            "rad",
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
