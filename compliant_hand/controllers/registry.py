"""Controllers by name, presets, and construction from configuration mappings.

Example:
    >>> ctrl = make_controller("adaptive", hand, preset="seed_exact")
    >>> ctrl = from_config("fixed", hand, {"tau_model": "none", "stiffness": 0.5})

Every unknown name (controller, parameter, preset, tau_model, config file) raises
:class:`~compliant_hand.exceptions.UnknownNameError`, whose message lists the valid names.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from compliant_hand.assets import tasks_dir
from compliant_hand.controllers.adaptive_impedance_controller import (
    PRESETS,
    AdaptiveImpedanceController,
    preset_parameters,
)
from compliant_hand.controllers.controller import Controller
from compliant_hand.controllers.fixed_impedance_controller import FixedImpedanceController
from compliant_hand.controllers.position_controller import PositionController
from compliant_hand.exceptions import InvalidParameterError, UnknownNameError
from compliant_hand.hand_model import HandModel

__all__ = [
    "CONTROLLERS",
    "PRESETS",
    "SHARED_KEYS",
    "allowed_parameters",
    "controller_config",
    "from_config",
    "make_controller",
]

#: name → controller class.
CONTROLLERS: dict[str, type[Controller]] = {
    "adaptive": AdaptiveImpedanceController,
    "fixed": FixedImpedanceController,
    "position": PositionController,
}

#: Keyword options every controller accepts (those of :class:`Controller`).
SHARED_KEYS = (
    "tau_model",
    "pi",
    "effort_limit",
    "max_target_velocity",
    "clip_targets",
    "stale_after",
    "sensor_watchdog",
)


def allowed_parameters(name: str) -> list[str]:
    """Keyword parameters accepted by controller ``name`` (plus ``"preset"`` for the adaptive one).

    Raises:
        UnknownNameError: unknown controller name.
    """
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
        UnknownNameError: unknown controller, parameter, preset or tau_model name (the
            message lists the valid ones).
        InvalidParameterError: a parameter value out of range.
    """
    cls = _lookup(name)
    allowed = allowed_parameters(name)
    unknown = [k for k in params if k not in allowed]
    if unknown:
        raise UnknownNameError(f"{name} controller parameter", unknown[0], allowed)
    preset = params.pop("preset", None)
    if preset is not None:
        params = {**preset_parameters(preset), **params}
    return cls(hand, **params)


def from_config(name: str, hand: HandModel, mapping: Mapping[str, Any] | None) -> Controller:
    """Build controller ``name`` from a configuration mapping (e.g. a YAML section).

    Lists are accepted for per-joint parameters. Unknown keys raise
    :class:`UnknownNameError` naming the key and the allowed ones.

    Raises:
        InvalidParameterError: ``mapping`` is not a mapping with string keys, or a value
            is out of range.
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
    documented gain sweep). ``config_dir`` replaces ``tasks/controllers``.

    Raises:
        UnknownNameError: no ``NAME.yaml`` in the folder (the message lists those there).
        InvalidParameterError: the file is not YAML or not a mapping.
    """
    folder = Path(config_dir) if config_dir is not None else tasks_dir() / "controllers"
    known = sorted(p.stem for p in folder.glob("*.yaml"))
    if not isinstance(name, str) or name not in known:  # also keeps the path inside the folder
        raise UnknownNameError("controller", str(name), known or list(CONTROLLERS))
    path = folder / f"{name}.yaml"
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise InvalidParameterError(f"{path.name}: invalid controller config YAML: {exc}") from None
    if not isinstance(data, dict):
        raise InvalidParameterError(f"{path.name}: expected a mapping of controller parameters")
    return data
