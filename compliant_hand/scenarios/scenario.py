"""Scenario files: loading, validation, and what a task needs to run.

A scenario is a YAML file (loaded with ``yaml.safe_load``) plus an MJCF fragment with
its objects. Every key is checked: an unknown key, a missing one or a bad number raises
:class:`ScenarioError` naming the file, the key and what is allowed. Paths inside a
scenario (the scene MJCF) must resolve inside the scenario's folder.

Schema (units SI, angles rad, positions in the hand's base frame = MuJoCo world frame)::

    name: grasp_ball              # registry name
    version: 1                    # bump when the task changes; written into every result
    description: text
    fingers: [TH, FF, LF]         # fingers the demonstrator moves (others hold initial_pose)
    hand:
      gravity: [0, -9.81, 0]      # gravity in the base frame: sets the mounting (palm down here)
      initial_pose: {rh_THJ4: 0.5}    # joints not named are 0 (clipped into the limits)
      fixed_joints: [rh_WRJ2, rh_WRJ1]  # held at their initial value (default: the wrist)
    scene: scenes/grasp_ball.xml  # MJCF fragment, relative to this file
    objects: [ball]               # bodies whose pose is logged; the first is "the" object
    duration: 6.5                 # [s]
    demonstrator:
      clearance: 0.005            # [m] key poses keep this far from the scenery (default 0.004)
      max_residual: 0.002         # [m] a fingertip target the IK misses by more is refused
      keyframes:                  # minimum-jerk interpolation between consecutive keyframes
        - {t: 0.0}
        - {t: 1.5, tips: {rh_thtip: [0, -0.004, -0.030]}, relative_to: ball}
        - {t: 3.0, joints: {rh_FFJ3: 0.8}}
    teleop:                       # the "TeachNet-like" perturbation of the reference
      bias_std: 0.02              # per-joint constant bias drawn once per episode [rad]
      noise_std: 0.01             # per-frame noise [rad]
      rate_hz: 30                 # camera rate: targets are held between frames
      latency: 0.05               # [s]
    events:
      - {t: 3.6, lower_support: support, distance: 0.05, duration: 0.5}   # a mocap body moved
                                  # along gravity by `distance` [m] in `duration` [s] (min-jerk)
      - {t: 4.0, remove_support: support}     # or: the body's geoms stop colliding
    seals:                        # equality constraints that break above a torque (screw caps)
      - {equality: cap_seal, breakaway_torque: 0.06}   # [N m]; the seal does not re-form
    success:
      kind: hold                  # hold | door | cap | touch (see compliant_hand.scenarios.tasks)
      ...                         # kind-specific thresholds
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from compliant_hand.exceptions import CompliantHandError
from compliant_hand.scenarios.success import SUCCESS_KINDS

FINGERS = ("TH", "FF", "MF", "RF", "LF")
TOP_KEYS = {
    "name",
    "version",
    "description",
    "fingers",
    "hand",
    "scene",
    "objects",
    "duration",
    "demonstrator",
    "teleop",
    "events",
    "seals",
    "success",
}
REQUIRED_TOP = {"name", "version", "hand", "scene", "objects", "duration", "demonstrator", "success"}
HAND_KEYS = {"gravity", "initial_pose", "fixed_joints"}
DEFAULT_FIXED_JOINTS = ("rh_WRJ2", "rh_WRJ1")  # the seed fixes the wrist
KEYFRAME_KEYS = {"t", "joints", "tips", "relative_to"}
TELEOP_KEYS = {"bias_std", "noise_std", "rate_hz", "latency"}
EVENT_ACTIONS = ("remove_support", "lower_support")
EVENT_KEYS = {"t", "distance", "duration", *EVENT_ACTIONS}
DEMONSTRATOR_KEYS = {"keyframes", "clearance", "max_residual"}
SEAL_KEYS = {"equality", "breakaway_torque"}
DEFAULT_CLEARANCE = 0.004  # [m] key poses' distance to the scenery
DEFAULT_MAX_RESIDUAL = 0.002  # [m] fingertip IK residual above which a key pose is refused


class ScenarioError(CompliantHandError, ValueError):
    """A scenario file is malformed; the message names the file, the key and what is allowed."""

    def __init__(self, path: str | Path, key: str, problem: str):
        self.path, self.key = str(path), key
        super().__init__(f"{path}: key '{key}': {problem}")


@dataclass(frozen=True)
class Keyframe:
    """One demonstrator key pose: absolute joint values and/or fingertip targets."""

    t: float
    joints: dict[str, float] = field(default_factory=dict)
    tips: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    relative_to: str | None = None


@dataclass(frozen=True)
class Teleop:
    """Parameters of the TeachNet-like perturbation of the reference (see :mod:`.demonstrator`)."""

    bias_std: float = 0.0
    noise_std: float = 0.0
    rate_hz: float = 30.0
    latency: float = 0.0

    def as_dict(self) -> dict[str, float]:
        """JSON-serialisable form."""
        return {
            "bias_std": self.bias_std,
            "noise_std": self.noise_std,
            "rate_hz": self.rate_hz,
            "latency": self.latency,
        }


@dataclass(frozen=True)
class Event:
    """A scripted change of the scene at time ``t`` [s].

    ``action`` is ``"lower_support"`` (the mocap body ``body`` moves ``distance`` [m] along
    gravity in ``duration`` [s], minimum-jerk) or ``"remove_support"`` (its geoms stop
    colliding at once; ``distance`` and ``duration`` are 0).
    """

    t: float
    action: str
    body: str
    distance: float = 0.0
    duration: float = 0.0

    @property
    def end(self) -> float:
        """When the change is complete [s]."""
        return self.t + self.duration


@dataclass(frozen=True)
class Seal:
    """An equality constraint of the scene that breaks, for good, above ``breakaway_torque`` [N m]."""

    equality: str
    breakaway_torque: float


@dataclass(frozen=True)
class ScenarioSpec:
    """A validated scenario file."""

    path: Path
    name: str
    version: int
    description: str
    fingers: tuple[str, ...]
    gravity: tuple[float, float, float]
    initial_pose: dict[str, float]
    fixed_joints: tuple[str, ...]
    scene_path: Path
    objects: tuple[str, ...]
    duration: float
    keyframes: tuple[Keyframe, ...]
    teleop: Teleop
    events: tuple[Event, ...]
    success: dict[str, Any]
    clearance: float = DEFAULT_CLEARANCE
    max_residual: float = DEFAULT_MAX_RESIDUAL
    seals: tuple[Seal, ...] = ()

    @property
    def release_time(self) -> float | None:
        """When the first scripted event starts (the support starts going) [s], or None."""
        return min((e.t for e in self.events), default=None)

    def scene_xml(self) -> str:
        """The MJCF fragment's text."""
        return self.scene_path.read_text()

    def summary(self) -> dict[str, Any]:
        """The parts written into result files."""
        return {
            "name": self.name,
            "version": self.version,
            "duration": self.duration,
            "teleop": self.teleop.as_dict(),
            "success": dict(self.success),
            "file": self.path.name,
            "sha256": self.content_hash(),
        }

    def content_hash(self) -> str:
        """SHA-256 (first 16 hex digits) of the scenario file and its scene: changes with any edit."""
        import hashlib

        digest = hashlib.sha256(self.path.read_bytes())
        digest.update(self.scene_path.read_bytes())
        return digest.hexdigest()[:16]


def _number(
    path: Path, key: str, value: Any, *, low: float | None = None, high: float | None = None
) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(path, key, f"expected a number, got {value!r}")
    value = float(value)
    if not np.isfinite(value):
        raise ScenarioError(path, key, f"expected a finite number, got {value!r}")
    if low is not None and value < low:
        raise ScenarioError(path, key, f"must be >= {low}, got {value}")
    if high is not None and value > high:
        raise ScenarioError(path, key, f"must be <= {high}, got {value}")
    return value


def _check_keys(
    path: Path, where: str, mapping: Any, allowed: set[str], required: set[str] | frozenset[str] = frozenset()
) -> dict:
    if not isinstance(mapping, dict):
        raise ScenarioError(
            path, where, f"expected a mapping with keys from {sorted(allowed)}, got {mapping!r}"
        )
    for key in mapping:
        if key not in allowed:
            prefix = f"{where}." if where else ""
            raise ScenarioError(path, f"{prefix}{key}", f"unknown key; allowed: {', '.join(sorted(allowed))}")
    for key in required:
        if key not in mapping:
            prefix = f"{where}." if where else ""
            raise ScenarioError(path, f"{prefix}{key}", "missing required key")
    return mapping


def _vector(path: Path, key: str, value: Any, size: int) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise ScenarioError(path, key, f"expected a list of {size} numbers, got {value!r}")
    return tuple(_number(path, f"{key}[{i}]", v) for i, v in enumerate(value))


def _xyz(path: Path, key: str, value: Any) -> tuple[float, float, float]:
    x, y, z = _vector(path, key, value, 3)
    return (x, y, z)


def _joint_values(path: Path, key: str, value: Any) -> dict[str, float]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ScenarioError(path, key, f"expected a mapping joint name -> angle [rad], got {value!r}")
    return {str(k): _number(path, f"{key}.{k}", v) for k, v in value.items()}


def resolve_inside(base: Path, relative: str, path_for_errors: Path, key: str) -> Path:
    """Resolve ``relative`` against ``base``; refuse paths that escape ``base``."""
    if not isinstance(relative, str) or not relative:
        raise ScenarioError(path_for_errors, key, f"expected a relative file path, got {relative!r}")
    base = base.resolve()
    target = (base / relative).resolve()
    if target != base and base not in target.parents:
        raise ScenarioError(path_for_errors, key, f"path {relative!r} escapes the scenario folder {base}")
    if not target.is_file():
        raise ScenarioError(path_for_errors, key, f"file not found: {target}")
    return target


def load_scenario_file(path: str | Path) -> ScenarioSpec:
    """Load and validate one scenario YAML file."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ScenarioError(path, "<file>", f"cannot read: {exc}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(path, "<file>", f"invalid YAML: {exc}") from None
    raw = _check_keys(path, "", raw, TOP_KEYS, REQUIRED_TOP)

    name = raw["name"]
    if not isinstance(name, str) or not name.isidentifier():
        raise ScenarioError(path, "name", f"expected an identifier-like string, got {name!r}")
    version = raw["version"]
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise ScenarioError(path, "version", f"expected an integer >= 1, got {version!r}")
    fingers_raw = raw.get("fingers", list(FINGERS))
    if not isinstance(fingers_raw, list):
        raise ScenarioError(
            path, "fingers", f"expected a list from {', '.join(FINGERS)}, got {fingers_raw!r}"
        )
    fingers = tuple(fingers_raw)
    for f in fingers:
        if f not in FINGERS:
            raise ScenarioError(path, "fingers", f"unknown finger {f!r}; allowed: {', '.join(FINGERS)}")

    hand = _check_keys(path, "hand", raw["hand"], HAND_KEYS, {"gravity"})
    gravity = _vector(path, "hand.gravity", hand["gravity"], 3)
    initial_pose = _joint_values(path, "hand.initial_pose", hand.get("initial_pose"))
    fixed = hand.get("fixed_joints", list(DEFAULT_FIXED_JOINTS))
    if not isinstance(fixed, list) or not all(isinstance(j, str) for j in fixed):
        raise ScenarioError(path, "hand.fixed_joints", f"expected a list of joint names, got {fixed!r}")

    scene_path = resolve_inside(path.parent, raw["scene"], path, "scene")
    objects = raw["objects"]
    if not isinstance(objects, list) or not objects or not all(isinstance(o, str) for o in objects):
        raise ScenarioError(path, "objects", f"expected a non-empty list of body names, got {objects!r}")
    duration = _number(path, "duration", raw["duration"], low=0.01, high=600.0)

    demo = _check_keys(path, "demonstrator", raw["demonstrator"], DEMONSTRATOR_KEYS, {"keyframes"})
    clearance = _number(
        path, "demonstrator.clearance", demo.get("clearance", DEFAULT_CLEARANCE), low=0.0, high=0.05
    )
    max_residual = _number(
        path, "demonstrator.max_residual", demo.get("max_residual", DEFAULT_MAX_RESIDUAL), low=0.0, high=0.05
    )
    frames_raw = demo["keyframes"]
    if not isinstance(frames_raw, list) or not frames_raw:
        raise ScenarioError(path, "demonstrator.keyframes", "expected a non-empty list of keyframes")
    keyframes = []
    last_t = -np.inf
    for i, fr in enumerate(frames_raw):
        where = f"demonstrator.keyframes[{i}]"
        fr = _check_keys(path, where, fr, KEYFRAME_KEYS, {"t"})
        t = _number(path, f"{where}.t", fr["t"], low=0.0, high=duration)
        if t <= last_t:
            raise ScenarioError(path, f"{where}.t", f"keyframe times must increase, got {t} after {last_t}")
        last_t = t
        tips_raw = fr.get("tips") or {}
        if not isinstance(tips_raw, dict):
            raise ScenarioError(path, f"{where}.tips", "expected a mapping tip frame -> [x, y, z]")
        tips = {str(k): _xyz(path, f"{where}.tips.{k}", v) for k, v in tips_raw.items()}
        relative_to = fr.get("relative_to")
        if relative_to is not None and relative_to not in objects:
            raise ScenarioError(
                path, f"{where}.relative_to", f"unknown object {relative_to!r}; allowed: {objects}"
            )
        keyframes.append(
            Keyframe(t, _joint_values(path, f"{where}.joints", fr.get("joints")), tips, relative_to)
        )

    teleop_raw = _check_keys(path, "teleop", raw.get("teleop") or {}, TELEOP_KEYS)
    teleop = Teleop(
        bias_std=_number(path, "teleop.bias_std", teleop_raw.get("bias_std", 0.0), low=0.0, high=1.0),
        noise_std=_number(path, "teleop.noise_std", teleop_raw.get("noise_std", 0.0), low=0.0, high=1.0),
        rate_hz=_number(path, "teleop.rate_hz", teleop_raw.get("rate_hz", 30.0), low=1.0, high=1000.0),
        latency=_number(path, "teleop.latency", teleop_raw.get("latency", 0.0), low=0.0, high=1.0),
    )
    events = []
    events_raw = raw.get("events") or []
    if not isinstance(events_raw, list):
        raise ScenarioError(path, "events", f"expected a list of events, got {events_raw!r}")
    for i, ev in enumerate(events_raw):
        events.append(_event(path, f"events[{i}]", ev, duration))
    seals = []
    seals_raw = raw.get("seals") or []
    if not isinstance(seals_raw, list):
        raise ScenarioError(path, "seals", f"expected a list of seals, got {seals_raw!r}")
    for i, seal in enumerate(seals_raw):
        seal = _check_keys(path, f"seals[{i}]", seal, SEAL_KEYS, SEAL_KEYS)
        torque = _number(path, f"seals[{i}].breakaway_torque", seal["breakaway_torque"], low=0.0)
        seals.append(Seal(str(seal["equality"]), torque))

    success = raw["success"]
    if (
        not isinstance(success, dict)
        or not isinstance(success.get("kind"), str)
        or success["kind"] not in SUCCESS_KINDS
    ):
        raise ScenarioError(path, "success.kind", f"expected one of {', '.join(SUCCESS_KINDS)}")
    keys = set(SUCCESS_KINDS[success["kind"]].keys)
    _check_keys(path, "success", success, keys, keys)
    for key, value in success.items():
        if key in ("kind", "object", "joint", "surface"):
            continue
        if key == "fingers":
            if not isinstance(value, list) or not all(f in FINGERS for f in value):
                raise ScenarioError(path, "success.fingers", f"expected a list from {', '.join(FINGERS)}")
            continue
        _number(path, f"success.{key}", value, low=0.0)

    return ScenarioSpec(
        path=path,
        name=name,
        version=version,
        description=str(raw.get("description", "")),
        fingers=fingers,
        gravity=gravity,  # type: ignore[arg-type]
        initial_pose=initial_pose,
        fixed_joints=tuple(fixed),
        scene_path=scene_path,
        objects=tuple(objects),
        duration=duration,
        keyframes=tuple(keyframes),
        teleop=teleop,
        events=tuple(events),
        success=dict(success),
        clearance=clearance,
        max_residual=max_residual,
        seals=tuple(seals),
    )


def _event(path: Path, where: str, ev: Any, duration: float) -> Event:
    ev = _check_keys(path, where, ev, EVENT_KEYS, {"t"})
    actions = [a for a in EVENT_ACTIONS if a in ev]
    if len(actions) != 1:
        raise ScenarioError(path, where, f"expected exactly one of {', '.join(EVENT_ACTIONS)}, got {ev!r}")
    action = actions[0]
    t = _number(path, f"{where}.t", ev["t"], low=0.0, high=duration)
    if action == "remove_support":
        for key in ("distance", "duration"):
            if key in ev:
                raise ScenarioError(path, f"{where}.{key}", "only a lower_support event takes it")
        return Event(t, action, str(ev[action]))
    for key in ("distance", "duration"):
        if key not in ev:
            raise ScenarioError(path, f"{where}.{key}", "missing required key (lower_support)")
    distance = _number(path, f"{where}.distance", ev["distance"], low=0.0, high=1.0)
    length = _number(path, f"{where}.duration", ev["duration"], low=0.001, high=duration)
    return Event(t, action, str(ev[action]), distance, length)
