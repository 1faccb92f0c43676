"""The MuJoCo-side loaders of :class:`~compliant_hand.hand_model.HandModel`, and its joint table.

:func:`load_mujoco` builds a hand from a compiled ``mujoco.MjModel`` or a file MuJoCo
loads (MJCF or URDF): the Pinocchio model of
:func:`~compliant_hand.hand_model.mujoco_import.pinocchio_from_mujoco`, the effort limits
of the actuators (or ``effort_limit=``), fingertip frames, and the
:class:`~compliant_hand.hand_model.description.Description` the MuJoCo plant builds the
same robot from. A joint no actuator limits gets a warning that names it.
"""

from __future__ import annotations

import copy
import math
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import pinocchio as pin

from compliant_hand.exceptions import ModelLoadError
from compliant_hand.hand_model.description import (
    Description,
    balance_urdf_inertias,
    default_package_dirs,
    read_description,
)
from compliant_hand.hand_model.mujoco_import import actuator_effort_limits, pinocchio_from_mujoco

if TYPE_CHECKING:
    from compliant_hand.hand_model.model import HandModel


def warn_unlimited(hand: HandModel, stacklevel: int = 3) -> None:
    """Warn, naming them, about joints without a finite effort limit."""
    bad = [n for n, e in zip(hand.joint_names, hand.model.effortLimit, strict=True) if not math.isfinite(e)]
    if bad:
        warnings.warn(
            f"{hand.name}: no effort limit for joints {bad} (no actuator limits them); the controllers "
            "will not saturate them. Pass effort_limit= (a number, an (nv,) array or {joint: N m})",
            stacklevel=stacklevel,
        )


def load_urdf(cls, path, armature, tip_frames, gravity, balance_inertia, package_dirs, name) -> HandModel:
    """See :meth:`HandModel.from_urdf`."""
    text = read_description(path, "URDF")
    changed: list[str] = []
    if balance_inertia:
        text, changed = balance_urdf_inertias(text, str(path))
        if changed:
            warnings.warn(
                f"{path.name}: inertias of {len(changed)} links violate the triangle inequality and "
                f"were replaced by their mean principal moment, as MuJoCo's balanceinertia does: "
                f"{', '.join(changed)}",
                stacklevel=3,
            )
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as exc:
        raise ModelLoadError(f"{path}: Pinocchio could not parse the URDF: {exc}") from None
    desc = Description("urdf", path, default_package_dirs(path, package_dirs))
    hand = cls(model, tip_frames=tip_frames, source=path, name=name, copy_model=False, description=desc)
    hand.balanced_links = changed
    if armature is not None:
        hand.set_armature(armature)
    if gravity is not None:
        hand.set_gravity(gravity)
    return hand


def _compile(path: Path) -> mujoco.MjModel:
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ModelLoadError(f"{path}: MuJoCo could not compile it: {exc}") from None


def load_mujoco(
    cls: type[HandModel],
    model_or_path: Any,
    *,
    root: str | None,
    tip_frames: Any,
    effort_limit: Any,
    name: str | None,
) -> HandModel:
    """See :meth:`HandModel.from_mujoco` (a path: :meth:`HandModel.from_mjcf` semantics)."""
    if isinstance(model_or_path, mujoco.MjModel):
        mj = copy.deepcopy(model_or_path)
        source, desc = "mujoco.MjModel", Description("mujoco", None, mj_model=mj, root=root)
        name = name or "mujoco_model"
    else:
        path = Path(model_or_path)
        kind = "URDF" if path.suffix.lower() == ".urdf" else "MJCF"
        read_description(path, kind)
        mj = _compile(path)
        source, name = str(path), name or path.stem
        # MuJoCo's own reading of a URDF has no editable spec with our flags: keep the compiled model
        desc = (
            Description("mujoco", None, mj_model=copy.deepcopy(mj), root=root)
            if kind == "URDF"
            else Description("mjcf", path, root=root)
        )
    imported = pinocchio_from_mujoco(mj, root, name)
    model = imported.model
    model.effortLimit = actuator_effort_limits(mj, imported.dof_ids)
    if tip_frames is None:
        frames = [f for f in model.frames if f.name.endswith("tip")]
        bodies = [f.name for f in frames if f.type == pin.FrameType.BODY]
        tip_frames = bodies or [f.name for f in frames if f.type == pin.FrameType.OP_FRAME]
    hand = cls(model, tip_frames=tip_frames, source=source, name=name, copy_model=False, description=desc)
    if effort_limit is not None:
        hand.set_effort_limit(effort_limit)
    warn_unlimited(hand, stacklevel=4)
    return hand


def describe(hand: HandModel) -> str:
    """Joint table: index, name, limits [rad], effort [N m], velocity [rad/s], damping, friction, armature."""
    lines = [
        f"{hand.name}: {hand.nv} DoF, {len(hand.tip_frames)} fingertips ({', '.join(hand.tip_frames)})",
        f"source: {hand.source}",
        f"gravity (base frame): {hand.gravity_vector.round(3)} m/s^2",
        f"{'#':>3}  {'joint':<14} {'lower':>8} {'upper':>8} {'effort':>7} {'vel':>6} "
        f"{'damp':>6} {'fric':>6} {'armature':>9}",
    ]
    m = hand.model
    for i, n in enumerate(hand.joint_names):
        lines.append(
            f"{i:>3}  {n:<14} {m.lowerPositionLimit[i]:>8.4f} {m.upperPositionLimit[i]:>8.4f} "
            f"{m.effortLimit[i]:>7.3g} {m.velocityLimit[i]:>6.3g} {m.damping[i]:>6.3g} "
            f"{m.friction[i]:>6.3g} {m.armature[i]:>9.2e}"
        )
    return "\n".join(lines)
