"""Controllers by name, presets, and construction from configuration mappings.

Example:
    >>> ctrl = make_controller("adaptive", hand, preset="seed_exact")
    >>> ctrl = from_config("fixed", hand, {"tau_model": "none", "stiffness": 0.5})
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from compliant_hand.controllers.adaptive_impedance_controller import AdaptiveImpedanceController
from compliant_hand.controllers.controller import Controller
from compliant_hand.controllers.fixed_impedance_controller import FixedImpedanceController
from compliant_hand.controllers.position_controller import PositionController
from compliant_hand.assets import tasks_dir
from compliant_hand.exceptions import InvalidParameterError, UnknownNameError
from compliant_hand.hand_model import HandModel

#: name → controller class.
CONTROLLERS: dict[str, type[Controller]] = {
    "adaptive": AdaptiveImpedanceController,
    "fixed": FixedImpedanceController,
    "position": PositionController,
}

#: Presets of the adaptive controller (parameter overrides on top of the constructor's
#: defaults). ``"default"`` is what we ship (= the constructor defaults, see the class
#: docstring for why); ``"seed_exact"`` is the paper; ``"seed_gravity"`` is the paper's
#: laws on top of gravity compensation (an ablation).
PRESETS: dict[str, dict[str, Any]] = {
    "default": {},
    "seed_exact": {
        "forgetting": False,
        "bounds": False,
        "tau_model": "none",
        "inertia_normalised": False,
        "tau_s": 1.0,
    },
    "seed_gravity": {"forgetting": False, "bounds": False, "tau_model": "gravity"},
}

SHARED_KEYS = ("tau_model", "pi", "effort_limit", "max_target_velocity", "clip_targets", "stale_after")


def allowed_parameters(name: str) -> list[str]:
    """Keyword parameters accepted by controller ``name`` (plus ``"preset"`` for the adaptive one)."""
    cls = _lookup(name)
    keys = [
        p.name
        for p in inspect.signature(cls.__init__).parameters.values()
        if p.kind == inspect.Parameter.KEYWORD_ONLY
    ]
    keys += [k for k in SHARED_KEYS if k not in keys]
    if cls is AdaptiveImpedanceController:
        keys.append("preset")
    return sorted(keys)


def _lookup(name: str) -> type[Controller]:
    try:
        return CONTROLLERS[name]
    except (KeyError, TypeError):
        raise UnknownNameError("controller", str(name), list(CONTROLLERS)) from None


def make_controller(name: str, hand: HandModel, **params: Any) -> Controller:
    """Build controller ``name`` ("adaptive" | "fixed" | "position") for ``hand``.

    ``preset=`` (adaptive only) picks an entry of :data:`PRESETS`; the other keyword
    arguments override it.

    Raises:
        UnknownNameError: unknown controller or preset name (the message lists the valid ones).
        InvalidParameterError: a parameter the controller does not accept.
    """
    cls = _lookup(name)
    allowed = allowed_parameters(name)
    unknown = [k for k in params if k not in allowed]
    if unknown:
        raise InvalidParameterError(
            f"unknown parameter {unknown[0]!r} for controller {name!r}; allowed: {', '.join(allowed)}"
        )
    preset = params.pop("preset", None)
    if preset is not None:
        if preset not in PRESETS:
            raise UnknownNameError("preset", str(preset), list(PRESETS))
        params = {**PRESETS[preset], **params}
    return cls(hand, **params)


def from_config(name: str, hand: HandModel, mapping: Mapping[str, Any] | None) -> Controller:
    """Build controller ``name`` from a configuration mapping (e.g. a YAML section).

    Lists are accepted for per-joint parameters. Unknown keys are rejected with a
    message naming the key and the allowed ones.
    """
    if mapping is None:
        mapping = {}
    if not isinstance(mapping, Mapping):
        raise InvalidParameterError(
            f"controller configuration must be a mapping, got {type(mapping).__name__}"
        )
    bad = [k for k in mapping if not isinstance(k, str)]
    if bad:
        raise InvalidParameterError(f"controller configuration keys must be strings, got {bad[0]!r}")
    return make_controller(name, hand, **dict(mapping))


def controller_config(name: str, config_dir: Path | None = None) -> dict:
    """Parameters of controller ``name`` from ``tasks/controllers/NAME.yaml`` (safe YAML).

    These are the settings the task campaigns run each controller with (from the
    documented gain sweep). Raises :class:`UnknownNameError` for a name without a file.
    """
    path = (config_dir or tasks_dir() / "controllers") / f"{name}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in path.parent.glob("*.yaml")) or list(CONTROLLERS)
        raise UnknownNameError("controller", str(name), known)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise InvalidParameterError(f"{path.name}: invalid controller config YAML: {exc}") from None
    if not isinstance(data, dict):
        raise InvalidParameterError(f"{path.name}: expected a mapping of controller parameters")
    return data
