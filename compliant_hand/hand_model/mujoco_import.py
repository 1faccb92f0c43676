"""MuJoCo → Pinocchio: the Pinocchio model of whatever MuJoCo compiled.

:func:`pinocchio_from_mujoco` walks a compiled ``mujoco.MjModel`` (or the subtree of one
body of it) and builds the ``pinocchio.Model`` whose M(q) and C(q, q̇) q̇ + g(q) equal
MuJoCo's ``mj_fullM`` and ``qfrc_bias``:

* **Bodies** in MuJoCo's order (parents first), placed by ``body_pos``/``body_quat``; each
  becomes a body frame; its compiled mass, centre of mass and principal inertia
  (``body_ipos``, ``body_iquat``, ``body_inertia``) are used, so inertias are exactly
  what MuJoCo simulates (balanced, taken from geoms, bounded, whatever the compiler did).
* **Joints**: hinge → revolute, slide → prismatic, about/along ``jnt_axis`` through
  ``jnt_pos``, applied in sequence in the body frame as ``mj_kinematics`` does. MuJoCo
  rotates by ``qpos − qpos0`` (a joint's ``ref``); the offset is folded into the body's
  placement, so Pinocchio's q equals MuJoCo's qpos. Ball and free joints are refused.
* **Per-dof terms**: ``dof_armature`` → ``armature``, ``dof_damping`` → ``damping``,
  ``dof_frictionloss`` → ``friction``, ``jnt_range`` → position limits (±inf where
  unlimited), gravity from ``opt.gravity``.
* **Sites** become operational frames (fingertip sites of MJCF hands).
* **Effort limits** (:func:`actuator_effort_limits`) from the actuators that drive each
  dof: ``forcerange`` where force-limited, else ``ctrlrange`` × gain for motors, times the
  transmission (gear, tendon coefficients), and the joint's ``actuatorfrcrange``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from compliant_hand.exceptions import ModelLoadError, UnknownNameError

_HINGE, _SLIDE = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
_TYPE_NAMES = {int(mujoco.mjtJoint.mjJNT_FREE): "free", int(mujoco.mjtJoint.mjJNT_BALL): "ball"}
_AXES = {
    (1.0, 0.0, 0.0): pin.JointModelRX,
    (0.0, 1.0, 0.0): pin.JointModelRY,
    (0.0, 0.0, 1.0): pin.JointModelRZ,
}
_SLIDES = {
    (1.0, 0.0, 0.0): pin.JointModelPX,
    (0.0, 1.0, 0.0): pin.JointModelPY,
    (0.0, 0.0, 1.0): pin.JointModelPZ,
}


@dataclass(frozen=True)
class Imported:
    """What :func:`pinocchio_from_mujoco` built.

    Attributes:
        model: the Pinocchio model (joints in MuJoCo order).
        dof_ids: MuJoCo dof index of each Pinocchio joint (nv,).
        body_names: MuJoCo bodies of the subtree, in order.
        site_names: the sites turned into frames.
    """

    model: pin.Model
    dof_ids: np.ndarray
    body_names: tuple[str, ...]
    site_names: tuple[str, ...]


def _name(mj: mujoco.MjModel, obj: mujoco.mjtObj, i: int, fallback: str) -> str:
    return mujoco.mj_id2name(mj, obj, i) or f"{fallback}{i}"


def _se3(quat: np.ndarray, pos: np.ndarray) -> pin.SE3:
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, np.asarray(quat, dtype=float))
    return pin.SE3(rot.reshape(3, 3), np.asarray(pos, dtype=float).copy())


def _axis_rotation(axis: np.ndarray, angle: float) -> pin.SE3:
    return pin.SE3(pin.AngleAxis(angle, axis).matrix(), np.zeros(3))


def _joint_model(jtype: int, axis: np.ndarray):
    key = tuple(float(a) for a in axis)
    if jtype == _HINGE:
        return _AXES[key]() if key in _AXES else pin.JointModelRevoluteUnaligned(axis)
    return _SLIDES[key]() if key in _SLIDES else pin.JointModelPrismaticUnaligned(axis)


def subtree_bodies(mj: mujoco.MjModel, root: str | None) -> list[int]:
    """Body ids of ``root``'s subtree (``None``: every body but the world), parents first.

    Raises:
        UnknownNameError: no body ``root``.
        ModelLoadError: ``root`` moves with a joint of one of its ancestors.
    """
    if root is None:
        return list(range(1, mj.nbody))
    rid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, root)
    if rid < 0:
        raise UnknownNameError(
            "body", root, [_name(mj, mujoco.mjtObj.mjOBJ_BODY, i, "body") for i in range(mj.nbody)]
        )
    ancestor = int(mj.body_parentid[rid])
    while ancestor > 0:
        if mj.body_jntnum[ancestor] > 0:
            raise ModelLoadError(
                f"root body {root!r} moves with the joints of its ancestor "
                f"{_name(mj, mujoco.mjtObj.mjOBJ_BODY, ancestor, 'body')!r}; pick a root welded to the world"
            )
        ancestor = int(mj.body_parentid[ancestor])
    inside = np.zeros(mj.nbody, dtype=bool)
    inside[rid] = True
    for b in range(rid + 1, mj.nbody):  # MuJoCo orders parents before children
        inside[b] = inside[mj.body_parentid[b]]
    return [int(b) for b in np.flatnonzero(inside)]


def pinocchio_from_mujoco(mj: mujoco.MjModel, root: str | None = None, name: str = "mujoco") -> Imported:
    """Build the Pinocchio model of ``mj`` (or of body ``root``'s subtree); see the module doc.

    Raises:
        ModelLoadError: ball or free joints in the subtree (named), or no joint at all.
        UnknownNameError: ``root`` is not a body of ``mj``.
    """
    bodies = subtree_bodies(mj, root)
    bad = [
        f"{_name(mj, mujoco.mjtObj.mjOBJ_JOINT, j, 'joint')} ({_TYPE_NAMES[int(mj.jnt_type[j])]})"
        for b in bodies
        for j in range(mj.body_jntadr[b], mj.body_jntadr[b] + mj.body_jntnum[b])
        if int(mj.jnt_type[j]) in _TYPE_NAMES
    ]
    if bad:
        raise ModelLoadError(
            f"free-flyer and ball joints are not supported (one-DoF hinge and slide joints only): "
            f"{', '.join(bad)}; pass root=<the hand's base body> to import only the hand's subtree"
        )
    data = mujoco.MjData(mj)
    mujoco.mj_kinematics(mj, data)  # at qpos0: the world placement of a welded root
    model = pin.Model()
    model.name = name
    # body id -> (Pinocchio joint it moves with, placement in that joint's frame, its frame id)
    state: dict[int, tuple[int, pin.SE3, int]] = {}
    if root is None:
        state[0] = (0, pin.SE3.Identity(), 0)
    else:
        rid = bodies[0]
        parent = int(mj.body_parentid[rid])
        state[parent] = (0, _se3(data.xquat[parent], data.xpos[parent]), 0)
    dof_ids = []
    for b in bodies:
        pj, placement, prev_frame = state[int(mj.body_parentid[b])]
        placement = placement * _se3(mj.body_quat[b], mj.body_pos[b])
        for j in range(mj.body_jntadr[b], mj.body_jntadr[b] + mj.body_jntnum[b]):
            jtype = int(mj.jnt_type[j])
            axis = np.asarray(mj.jnt_axis[j], dtype=float)
            axis = axis / np.linalg.norm(axis)
            anchor = np.asarray(mj.jnt_pos[j], dtype=float)
            offset = float(mj.qpos0[mj.jnt_qposadr[j]])
            jname = _name(mj, mujoco.mjtObj.mjOBJ_JOINT, j, "joint")
            at = placement * pin.SE3(np.eye(3), anchor) if jtype == _HINGE else placement
            pj = model.addJoint(pj, _joint_model(jtype, axis), at, jname)
            prev_frame = model.addJointFrame(pj, prev_frame)
            dof = int(mj.jnt_dofadr[j])
            dof_ids.append(dof)
            lo, hi = (float(v) for v in mj.jnt_range[j]) if mj.jnt_limited[j] else (-math.inf, math.inf)
            iv = model.joints[pj].idx_v
            model.lowerPositionLimit[iv] = lo
            model.upperPositionLimit[iv] = hi
            model.armature[iv] = float(mj.dof_armature[dof])
            model.damping[iv] = float(mj.dof_damping[dof])
            model.friction[iv] = float(mj.dof_frictionloss[dof])
            model.velocityLimit[iv] = math.inf
            model.effortLimit[iv] = math.inf
            if jtype == _HINGE:
                placement = _axis_rotation(axis, -offset) * pin.SE3(np.eye(3), -anchor)
            else:
                placement = pin.SE3(np.eye(3), -offset * axis)
        inertia_frame = _se3(mj.body_iquat[b], mj.body_ipos[b])
        rotational = inertia_frame.rotation @ np.diag(mj.body_inertia[b]) @ inertia_frame.rotation.T
        inertia = pin.Inertia(
            float(mj.body_mass[b]), np.asarray(mj.body_ipos[b], dtype=float).copy(), rotational
        )
        model.appendBodyToJoint(pj, inertia, placement)
        frame = model.addBodyFrame(_name(mj, mujoco.mjtObj.mjOBJ_BODY, b, "body"), pj, placement, prev_frame)
        state[b] = (pj, placement, frame)
    if model.nv == 0:
        raise ModelLoadError(
            f"MuJoCo model {name!r} has no hinge or slide joint{'' if root is None else ' under ' + root}"
        )
    inside = set(bodies)
    sites = []
    for s in range(mj.nsite):
        b = int(mj.site_bodyid[s])
        if b not in inside:
            continue
        pj, placement, frame = state[b]
        sname = _name(mj, mujoco.mjtObj.mjOBJ_SITE, s, "site")
        model.addFrame(
            pin.Frame(
                sname, pj, frame, placement * _se3(mj.site_quat[s], mj.site_pos[s]), pin.FrameType.OP_FRAME
            )
        )
        sites.append(sname)
    gravity_off = bool(mj.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_GRAVITY))
    model.gravity = pin.Motion(
        np.zeros(3) if gravity_off else np.array(mj.opt.gravity, dtype=float), np.zeros(3)
    )
    names = tuple(_name(mj, mujoco.mjtObj.mjOBJ_BODY, b, "body") for b in bodies)
    return Imported(model, np.array(dof_ids, dtype=int), names, tuple(sites))


def actuator_moments(mj: mujoco.MjModel) -> np.ndarray:
    """Dense actuator moment arms at ``qpos0`` (nu, nv): joint force = momentᵀ · actuator force."""
    data = mujoco.MjData(mj)
    mujoco.mj_forward(mj, data)
    moment = np.zeros((mj.nu, mj.nv))
    if mj.nu:
        mujoco.mju_sparse2dense(
            moment,
            data.actuator_moment.reshape(-1),
            data.moment_rownnz,
            data.moment_rowadr,
            data.moment_colind,
        )
    return moment


def _symmetric_bound(lo: float, hi: float) -> float:
    """The largest |x| reachable on both sides of 0 (one-sided ranges: the larger side)."""
    if lo < 0 < hi:
        return min(-lo, hi)
    return max(abs(lo), abs(hi))


def is_motor(mj: mujoco.MjModel, a: int) -> bool:
    """Whether actuator ``a`` is a plain torque motor: fixed gain, no bias, no activation dynamics."""
    return (
        int(mj.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
        and int(mj.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_NONE)
        and int(mj.actuator_dyntype[a]) == int(mujoco.mjtDyn.mjDYN_NONE)
    )


def actuator_force_limits(mj: mujoco.MjModel) -> np.ndarray:
    """Per actuator the largest force it can exert both ways (nu,) [N or N m] (inf: none).

    ``forcerange`` where the actuator is force-limited; for a motor also ``ctrlrange`` × gain.
    """
    out = np.full(mj.nu, math.inf)
    for a in range(mj.nu):
        if mj.actuator_forcelimited[a]:
            out[a] = _symmetric_bound(*mj.actuator_forcerange[a])
        if is_motor(mj, a) and mj.actuator_ctrllimited[a]:
            out[a] = min(
                out[a], abs(float(mj.actuator_gainprm[a, 0])) * _symmetric_bound(*mj.actuator_ctrlrange[a])
            )
    return out


def actuator_effort_limits(mj: mujoco.MjModel, dof_ids: Sequence[int]) -> np.ndarray:
    """Joint effort limits (len(dof_ids),) [N m or N] from the actuators and ``actuatorfrcrange``.

    Each dof's limit is Σ_a |moment_a,dof| · F_a over the actuators that drive it (F_a from
    :func:`actuator_force_limits`), then the joint's ``actuatorfrcrange`` where limited;
    inf where nothing limits it.
    """
    dof_ids = np.asarray(dof_ids, dtype=int)
    moment = np.abs(actuator_moments(mj)[:, dof_ids]) if mj.nu else np.zeros((0, len(dof_ids)))
    force = actuator_force_limits(mj)
    effort = np.full(len(dof_ids), math.inf)
    for k in range(len(dof_ids)):
        drives = moment[:, k] > 0
        if drives.any():
            with np.errstate(invalid="ignore"):
                effort[k] = float(np.sum(moment[drives, k] * force[drives]))
    dof_joint = {int(mj.jnt_dofadr[j]): j for j in range(mj.njnt)}
    for k, dof in enumerate(dof_ids):
        j = dof_joint[int(dof)]
        if mj.jnt_actfrclimited[j]:
            effort[k] = min(effort[k], _symmetric_bound(*mj.jnt_actfrcrange[j]))
    return effort
