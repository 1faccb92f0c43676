"""Build the MuJoCo model of a hand (plus optional task objects) with MjSpec.

The plant is MuJoCo's *own* reading of the hand's description (``hand.description``: a
URDF, or an MJCF file), so comparing it with Pinocchio is a real cross-check. A hand
loaded from a compiled ``mujoco.MjModel`` has no spec to edit: ``HandSim(hand)`` simulates
a copy of that model directly. For a **URDF**, deliberately:

* **Visuals** are stripped before MuJoCo sees the file (they are only drawn by meshcat).
  **Collision meshes** (STL, OBJ) are kept: their ``package://`` paths are resolved
  through the hand's package folders, as Pinocchio resolves them.
* **Compiler flags** are forced: ``fusestatic="false"`` keeps tip links as (massless)
  bodies, ``discardvisual="true"``, ``inertiafromgeom="false"`` (a link without
  ``<inertial>`` stays massless, as in Pinocchio), and ``balanceinertia`` is on exactly
  when the :class:`HandModel` balanced inertias on load, so both sides use the same inertias.
* **Capsules**: the URDF writes each capsule as a cylinder plus two spheres (urdfdom has
  no capsule); the triples named ``<link>__capsule<i>__{cyl,sph0,sph1}`` are fused back
  into one capsule geom, which is the same solid with smoother contacts.
* **Armature** is copied from the HandModel (Pinocchio ``model.armature``), because the
  URDF cannot carry it and MuJoCo's reader imports none.
* **Actuators**: one ``motor`` per joint (gear 1, ``ctrlrange`` = ± effort limit). The
  joints' ``actuatorfrcrange`` that MuJoCo derives from the URDF ``effort`` is kept: it is
  the same bound, so it never clips a command the controller's saturation let through.
  With ``coupling="j0"``, each pair in ``hand.coupled_pairs`` (Shadow: J1 and J2 of FF,
  MF, RF, LF) is driven instead by one motor on a fixed tendon J0 = J1 + J2, as on the
  real hand: 20 actuators for 24 joints.
* **Contacts**: a body welded to the world (the Shadow forearm) is not filtered against
  its children by MuJoCo's parent filter, so those pairs are excluded explicitly, plus
  the pairs listed in ``hand.collision_exclude``.

For an **MJCF** file the model is the file as MuJoCo compiles it, with the hand's
timestep, integrator, gravity and armature. Its actuators are kept when they are torque
motors; position or velocity servos are refused unless ``replace_actuators="motor"``
(:mod:`~compliant_hand.sim.actuators`). A file without actuators on the hand gets the
URDF's motors (and ``coupling="j0"``).
"""

from __future__ import annotations

import contextlib
import re
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np

from compliant_hand.exceptions import InvalidParameterError, ModelLoadError
from compliant_hand.hand_model import HandModel
from compliant_hand.hand_model.description import resolve_resource
from compliant_hand.sim.actuators import (
    check_replacement,
    hand_actuators,
    motor_ranges,
    motorize_spec,
    require_motors,
)

DEFAULT_TIMESTEP = 0.001  # [s]: 1 kHz, the control rate of every task
COUPLINGS = ("none", "j0")
_CAPSULE_PART = re.compile(r"^(?P<base>.+__capsule\d+)__cyl$")
_MESH_FORMATS = (".stl", ".obj", ".msh")


def no_description_error(hand: HandModel) -> ModelLoadError:
    """The error for a hand that carries no robot description (a bare ``pinocchio.Model``)."""
    return ModelLoadError(
        f"{hand.name}: a MuJoCo plant needs the robot's description, and this hand has none "
        f"(source {hand.source!r}). Load it with HandModel.from_urdf(path, package_dirs=...), "
        "HandModel.from_mjcf(path) or HandModel.from_mujoco(mj_model), or pass the compiled model "
        "yourself: HandSim(hand, mj_model)"
    )


def _urdf_text_for_mujoco(hand: HandModel) -> str:
    desc = hand.description
    path = desc.path
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelLoadError(f"{path}: cannot read the hand URDF for MuJoCo: {exc}") from None
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
        for mesh in link.findall("collision/geometry/mesh"):
            file = resolve_resource(mesh.get("filename", ""), Path(path), desc.package_dirs)
            if file.suffix.lower() not in _MESH_FORMATS:
                raise ModelLoadError(
                    f"{path}: link {link.get('name')!r} has a collision mesh MuJoCo cannot read "
                    f"({file.name}); MuJoCo reads {', '.join(_MESH_FORMATS)} meshes"
                )
            mesh.set("filename", str(file))
    mj = root.find("mujoco")
    if mj is None:
        mj = ET.SubElement(root, "mujoco")
    compiler = mj.find("compiler")
    if compiler is None:
        compiler = ET.SubElement(mj, "compiler")
    compiler.set("angle", "radian")
    compiler.set("discardvisual", "true")
    compiler.set("fusestatic", "false")
    compiler.set("strippath", "false")
    compiler.set("inertiafromgeom", "false")
    compiler.set("balanceinertia", "true" if hand.balanced_links else "false")
    return ET.tostring(root, encoding="unicode")


def _fuse_capsules(spec: mujoco.MjSpec) -> int:
    by_name = {g.name: g for g in spec.geoms}
    fused = 0
    for name, geom in list(by_name.items()):
        match = _CAPSULE_PART.match(name)
        if not match:
            continue
        base = match["base"]
        spheres = [by_name.get(f"{base}__sph0"), by_name.get(f"{base}__sph1")]
        if any(s is None for s in spheres):
            continue
        radius, length = float(geom.size[0]), 2.0 * float(geom.size[1])
        geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
        geom.size = [radius, 0.5 * length, 0.0]
        geom.name = base
        for sphere in spheres:
            spec.delete(sphere)
        fused += 1
    return fused


def _static_children(spec: mujoco.MjSpec) -> list[tuple[str, str]]:
    pairs = []
    for body in spec.worldbody.bodies:
        if body.first_joint() is None:
            pairs += [(body.name, child.name) for child in body.bodies]
    return pairs


def _add_motors(spec: mujoco.MjSpec, hand: HandModel, coupling: str) -> None:
    """One motor per joint (``motor_<joint>``), or J0 tendon motors for the coupled pairs."""
    effort = hand.effort_limit

    def add(name: str, target: str, trn: mujoco.mjtTrn, limit: float) -> None:
        limited = bool(np.isfinite(limit))
        spec.add_actuator(
            name=name,
            target=target,
            trntype=trn,
            gainprm=[1.0] + [0.0] * 9,
            ctrllimited=limited,
            ctrlrange=[-limit, limit] if limited else [0.0, 0.0],
        )

    coupled = {j for pair in (hand.coupled_pairs if coupling == "j0" else []) for j in pair[:2]}
    for i, name in enumerate(hand.joint_names):
        if name not in coupled:
            add(f"motor_{name}", name, mujoco.mjtTrn.mjTRN_JOINT, float(effort[i]))
    if coupling == "j0":
        for j1, j2, tendon_name in hand.coupled_pairs:
            tendon = spec.add_tendon(name=tendon_name)
            tendon.wrap_joint(j1, 1.0)
            tendon.wrap_joint(j2, 1.0)
            limit = float(min(effort[hand.joint_index(j1)], effort[hand.joint_index(j2)]))
            add(f"motor_{tendon_name}", tendon_name, mujoco.mjtTrn.mjTRN_TENDON, limit)


def _set_armature(spec: mujoco.MjSpec, hand: HandModel) -> None:
    armature = hand.armature
    for i, name in enumerate(hand.joint_names):
        joint = spec.joint(name)
        if joint is None:
            raise ModelLoadError(f"{hand.source}: MuJoCo has no joint {name!r}")
        joint.armature = float(armature[i])


def _urdf_spec(hand: HandModel, coupling: str, fuse_capsules: bool) -> mujoco.MjSpec:
    try:
        spec = mujoco.MjSpec.from_string(_urdf_text_for_mujoco(hand))
    except ValueError as exc:
        raise ModelLoadError(f"{hand.source}: MuJoCo could not load the URDF: {exc}") from None
    spec.modelname = hand.name
    if fuse_capsules:
        _fuse_capsules(spec)
    _set_armature(spec, hand)
    for a, b in _static_children(spec) + list(hand.collision_exclude):
        spec.add_exclude(bodyname1=a, bodyname2=b)
    _add_motors(spec, hand, coupling)
    return spec


def _mjcf_spec(hand: HandModel, coupling: str, replace_actuators: str | None) -> mujoco.MjSpec:
    path = hand.description.path
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        compiled = spec.compile()
    except ValueError as exc:
        raise ModelLoadError(f"{path}: MuJoCo could not compile the MJCF: {exc}") from None
    _set_armature(spec, hand)
    dofs = [int(compiled.jnt_dofadr[compiled.joint(n).id]) for n in hand.joint_names]
    actuators = hand_actuators(compiled, dofs)
    if not actuators:
        _add_motors(spec, hand, coupling)
        return spec
    if coupling != "none":
        raise InvalidParameterError(
            f"{path} has its own actuators; coupling={coupling!r} applies to URDFs only"
        )
    if replace_actuators == "motor":
        effort = {d: float(e) for d, e in zip(dofs, hand.effort_limit, strict=True)}
        motorize_spec(spec, actuators, motor_ranges(compiled, actuators, effort))
    else:
        require_motors(compiled, actuators)
    return spec


def build_hand_spec(
    hand: HandModel,
    *,
    coupling: str = "none",
    timestep: float = DEFAULT_TIMESTEP,
    fuse_capsules: bool = True,
    replace_actuators: str | None = None,
) -> mujoco.MjSpec:
    """The MuJoCo spec of ``hand`` with motors, armature, exclusions and gravity set.

    Args:
        hand: the Pinocchio-side model; its description (``hand.description``: a URDF or
            an MJCF file) is what MuJoCo loads.
        coupling: ``"none"`` (every joint torque-actuated) or ``"j0"`` (see module doc).
        timestep: simulation step [s], at most 0.002.
        fuse_capsules: turn cylinder + sphere triples back into capsules (URDF).
        replace_actuators: ``"motor"`` turns an MJCF's position/velocity actuators into
            motors on the same joints and tendons (``ctrlrange`` from their force limits);
            ``None`` (default) refuses them.

    Raises:
        ModelLoadError: the hand has no description, or one loaded from a compiled model
            (simulate it with ``HandSim(hand)``), or non-motor actuators without
            ``replace_actuators="motor"``, or actuators that drive something else.
    """
    if coupling not in COUPLINGS:
        raise InvalidParameterError(f"coupling must be one of {COUPLINGS}, got {coupling!r}")
    if not 0.0 < timestep <= 0.002:
        raise InvalidParameterError(f"timestep must be in (0, 0.002] s, got {timestep}")
    if coupling == "j0" and not hand.coupled_pairs:
        raise InvalidParameterError(f"coupling='j0' needs hand.coupled_pairs; {hand.name} defines none")
    check_replacement(replace_actuators)
    desc = hand.description
    if desc is None:
        raise no_description_error(hand)
    if desc.kind == "mujoco":
        raise ModelLoadError(
            f"{hand.name} was loaded from a compiled mujoco.MjModel, which has no editable spec: simulate it "
            "with HandSim(hand) (a copy of that model), or load the hand with HandModel.from_mjcf(path) "
            "to attach it into scenes"
        )
    spec = (
        _urdf_spec(hand, coupling, fuse_capsules)
        if desc.kind == "urdf"
        else _mjcf_spec(hand, coupling, replace_actuators)
    )
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = hand.gravity_vector
    return spec


@contextlib.contextmanager
def quiet_empty_prefix(silence_all: bool = False) -> Iterator[None]:
    """Silence MuJoCo's notice that a hand attached with an empty prefix may not round-trip.

    The empty prefix keeps the hand's joint names as they are. Other MuJoCo warnings are
    printed, unless ``silence_all``.
    """
    previous = mujoco.get_mju_user_warning()
    if silence_all:
        mujoco.set_mju_user_warning(lambda msg: None)
    else:
        mujoco.set_mju_user_warning(
            lambda msg: None if "empty prefix" in msg else print(f"MuJoCo warning: {msg}")
        )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        mujoco.set_mju_user_warning(previous)


def build_scene_spec(
    hand: HandModel,
    scene_xml: str | None = None,
    *,
    coupling: str = "none",
    timestep: float = DEFAULT_TIMESTEP,
    fixed_joints: dict[str, float] | None = None,
    replace_actuators: str | None = None,
) -> mujoco.MjSpec:
    """The uncompiled spec :func:`build_scene` compiles (same arguments); e.g. to save it as MJCF."""
    hand_spec = build_hand_spec(
        hand, coupling=coupling, timestep=timestep, replace_actuators=replace_actuators
    )
    for name, value in (fixed_joints or {}).items():
        hand.joint_index(name)  # raises UnknownNameError listing the joints
        eq = hand_spec.add_equality(
            type=mujoco.mjtEq.mjEQ_JOINT, objtype=mujoco.mjtObj.mjOBJ_JOINT, name1=name
        )
        eq.name = f"fix_{name}"
        eq.data[:5] = [float(value), 0.0, 0.0, 0.0, 0.0]
    if scene_xml is None:
        return hand_spec
    try:
        scene = mujoco.MjSpec.from_string(scene_xml)
    except ValueError as exc:
        raise ModelLoadError(f"task scene MJCF is malformed: {exc}") from None
    scene.modelname = f"{hand.name}_scene"
    scene.compiler.degree = False
    scene.option.timestep = hand_spec.option.timestep
    scene.option.integrator = hand_spec.option.integrator
    scene.option.gravity = hand_spec.option.gravity
    frame = scene.worldbody.add_frame()
    with quiet_empty_prefix():
        scene.attach(hand_spec, frame=frame, prefix="")
    return scene


def build_scene(
    hand: HandModel,
    scene_xml: str | None = None,
    *,
    coupling: str = "none",
    timestep: float = DEFAULT_TIMESTEP,
    fixed_joints: dict[str, float] | None = None,
    replace_actuators: str | None = None,
) -> mujoco.MjModel:
    """Compile the hand attached into a task scene.

    Args:
        hand: the hand (see :func:`build_hand_spec`).
        scene_xml: MJCF text of the task's objects (a whole ``<mujoco>`` document: assets,
            static geoms, bodies with joints). Its ``<option>`` is overridden by the hand's
            timestep, integrator and gravity so the plant matches the Pinocchio model, and
            its angles are always read in radians (MJCF's default is degrees, which would
            silently turn a hinge range of 1.2 rad into 1.2°). ``None`` gives the bare hand.
        coupling: ``"none"`` or ``"j0"``.
        timestep: simulation step [s].
        fixed_joints: hand joints held at a value [rad] by a MuJoCo joint equality
            constraint (the seed fixes the wrist); their motors still exist, so the
            controller's torque on them is simply resisted by the constraint.
        replace_actuators: see :func:`build_hand_spec`.
    """
    spec = build_scene_spec(
        hand,
        scene_xml,
        coupling=coupling,
        timestep=timestep,
        fixed_joints=fixed_joints,
        replace_actuators=replace_actuators,
    )
    if scene_xml is None:
        return spec.compile()
    with quiet_empty_prefix():
        try:
            return spec.compile()
        except ValueError as exc:
            raise ModelLoadError(f"task scene does not compile with the hand: {exc}") from None
