"""Build the MuJoCo model of a hand (plus optional task objects) with MjSpec.

The plant is MuJoCo's *own* reading of the hand's URDF, so comparing it with Pinocchio
is a real cross-check. What this module does on top, deliberately:

* **Visuals** are stripped before MuJoCo sees the file (they are only drawn by meshcat),
  so mesh paths like ``package://`` never need resolving.
* **Compiler flags** are forced: ``fusestatic="false"`` keeps tip links as (massless)
  bodies, ``discardvisual="true"``, and ``balanceinertia`` is on exactly when the
  :class:`HandModel` balanced inertias on load, so both sides use the same inertias.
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
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import mujoco

from compliant_hand.exceptions import InvalidParameterError, ModelLoadError
from compliant_hand.hand_model import HandModel

DEFAULT_TIMESTEP = 0.001  # [s]: 1 kHz, the control rate of every task
COUPLINGS = ("none", "j0")
_CAPSULE_PART = re.compile(r"^(?P<base>.+__capsule\d+)__cyl$")


def _urdf_text_for_mujoco(hand: HandModel) -> str:
    path = hand.source
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelLoadError(f"{path}: cannot read the hand URDF for MuJoCo: {exc}") from None
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
        for collision in link.findall("collision"):
            if collision.find("geometry/mesh") is not None:
                raise ModelLoadError(
                    f"{path}: link {link.get('name')!r} has a mesh collision geometry; the plant builder "
                    "supports primitive collision shapes only"
                )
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


def build_hand_spec(
    hand: HandModel,
    *,
    coupling: str = "none",
    timestep: float = DEFAULT_TIMESTEP,
    fuse_capsules: bool = True,
) -> mujoco.MjSpec:
    """The MuJoCo spec of ``hand`` with motors, armature, exclusions and gravity set.

    Args:
        hand: the Pinocchio-side model; its URDF (``hand.source``) is what MuJoCo loads.
        coupling: ``"none"`` (every joint torque-actuated) or ``"j0"`` (see module doc).
        timestep: simulation step [s], at most 0.002.
        fuse_capsules: turn cylinder + sphere triples back into capsules.
    """
    if coupling not in COUPLINGS:
        raise InvalidParameterError(f"coupling must be one of {COUPLINGS}, got {coupling!r}")
    if not 0.0 < timestep <= 0.002:
        raise InvalidParameterError(f"timestep must be in (0, 0.002] s, got {timestep}")
    if coupling == "j0" and not hand.coupled_pairs:
        raise InvalidParameterError(f"coupling='j0' needs hand.coupled_pairs; {hand.name} defines none")
    if not str(hand.source).endswith(".urdf"):
        raise ModelLoadError(f"the MuJoCo plant is built from a URDF; {hand.name} came from {hand.source}")
    try:
        spec = mujoco.MjSpec.from_string(_urdf_text_for_mujoco(hand))
    except ValueError as exc:
        raise ModelLoadError(f"{hand.source}: MuJoCo could not load the URDF: {exc}") from None
    spec.modelname = hand.name
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = hand.gravity_vector
    if fuse_capsules:
        _fuse_capsules(spec)

    armature = hand.armature
    for i, name in enumerate(hand.joint_names):
        joint = spec.joint(name)
        if joint is None:
            raise ModelLoadError(f"{hand.source}: MuJoCo has no joint {name!r}")
        joint.armature = float(armature[i])

    for a, b in _static_children(spec) + list(hand.collision_exclude):
        spec.add_exclude(bodyname1=a, bodyname2=b)

    effort = hand.effort_limit
    coupled = {j for pair in (hand.coupled_pairs if coupling == "j0" else []) for j in pair[:2]}
    for i, name in enumerate(hand.joint_names):
        if name in coupled:
            continue
        spec.add_actuator(
            name=f"motor_{name}",
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gainprm=[1.0] + [0.0] * 9,
            ctrllimited=True,
            ctrlrange=[-effort[i], effort[i]],
        )
    if coupling == "j0":
        for j1, j2, tendon_name in hand.coupled_pairs:
            tendon = spec.add_tendon(name=tendon_name)
            tendon.wrap_joint(j1, 1.0)
            tendon.wrap_joint(j2, 1.0)
            limit = float(min(effort[hand.joint_index(j1)], effort[hand.joint_index(j2)]))
            spec.add_actuator(
                name=f"motor_{tendon_name}",
                target=tendon_name,
                trntype=mujoco.mjtTrn.mjTRN_TENDON,
                gainprm=[1.0] + [0.0] * 9,
                ctrllimited=True,
                ctrlrange=[-limit, limit],
            )
    return spec


def build_scene(
    hand: HandModel,
    scene_xml: str | None = None,
    *,
    coupling: str = "none",
    timestep: float = DEFAULT_TIMESTEP,
    fixed_joints: dict[str, float] | None = None,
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
    """
    hand_spec = build_hand_spec(hand, coupling=coupling, timestep=timestep)
    for name, value in (fixed_joints or {}).items():
        hand.joint_index(name)  # raises UnknownNameError listing the joints
        eq = hand_spec.add_equality(
            type=mujoco.mjtEq.mjEQ_JOINT, objtype=mujoco.mjtObj.mjOBJ_JOINT, name1=name
        )
        eq.name = f"fix_{name}"
        eq.data[:5] = [float(value), 0.0, 0.0, 0.0, 0.0]
    if scene_xml is None:
        return hand_spec.compile()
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
    import warnings

    # An empty prefix keeps the hand's joint names as they are; MuJoCo warns (in Python and
    # from C) that such a model may not round-trip through XML, which we never do.
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(
        lambda msg: None if "empty prefix" in msg else print(f"MuJoCo warning: {msg}")
    )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scene.attach(hand_spec, frame=frame, prefix="")
            try:
                return scene.compile()
            except ValueError as exc:
                raise ModelLoadError(f"task scene does not compile with the hand: {exc}") from None
    finally:
        mujoco.set_mju_user_warning(previous)
