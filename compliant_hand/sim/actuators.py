"""Which actuators of a MuJoCo model drive the hand, and turning servos into torque motors.

The plant maps actuators by what they drive, never by name: an actuator belongs to the
hand when its transmission is one of the hand's joints or a fixed tendon made of hand
joints. Torque control needs *motors* (force = gain·ctrl, no bias, no activation state): a
position or velocity servo would add its own feedback to the controller's torque.
:func:`motorize_model` / :func:`motorize_spec` replace such actuators by motors on the same
joints and tendons, with ``ctrlrange`` taken from their force limits
(``replace_actuators="motor"`` of :class:`~compliant_hand.sim.hand_sim.HandSim` and
:func:`~compliant_hand.sim.scene.build_hand_spec`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from compliant_hand.exceptions import InvalidParameterError, ModelLoadError
from compliant_hand.hand_model.mujoco_import import actuator_force_limits, actuator_moments, is_motor

#: Values of ``replace_actuators``.
REPLACEMENTS = (None, "motor")
_TRN = mujoco.mjtTrn


def check_replacement(replace_actuators: str | None) -> None:
    """Raise :class:`InvalidParameterError` unless ``replace_actuators`` is ``None`` or ``"motor"``."""
    if replace_actuators not in REPLACEMENTS:
        raise InvalidParameterError(f"replace_actuators must be None or 'motor', got {replace_actuators!r}")


def _actuator_name(mj: mujoco.MjModel, a: int) -> str:
    return mj.actuator(a).name or f"actuator{a}"


def hand_actuators(mj: mujoco.MjModel, hand_dofs: Sequence[int]) -> list[int]:
    """The actuators that drive the hand (joint or fixed tendon of hand joints), in id order.

    Raises:
        ModelLoadError: an actuator drives something else (another joint, a tendon with a
            non-hand joint, a spatial tendon, a site, a body); the message names them.
    """
    dofs = {int(d) for d in hand_dofs}
    out, bad = [], []
    for a in range(mj.nu):
        trn, target = int(mj.actuator_trntype[a]), int(mj.actuator_trnid[a, 0])
        if trn == int(_TRN.mjTRN_JOINT):
            ok = int(mj.jnt_dofadr[target]) in dofs and int(mj.jnt_type[target]) in (2, 3)
            what = f"joint {mj.joint(target).name!r}"
        elif trn == int(_TRN.mjTRN_TENDON):
            start, num = int(mj.tendon_adr[target]), int(mj.tendon_num[target])
            kinds = mj.wrap_type[start : start + num]
            joints = mj.wrap_objid[start : start + num]
            fixed = bool((kinds == int(mujoco.mjtWrap.mjWRAP_JOINT)).all())
            ok = fixed and all(int(mj.jnt_dofadr[j]) in dofs for j in joints)
            what = f"{'fixed' if fixed else 'spatial'} tendon {mj.tendon(target).name!r}"
        else:
            ok, what = False, f"a {_TRN(trn).name[7:].lower()} transmission"
        if ok:
            out.append(a)
        else:
            bad.append(f"{_actuator_name(mj, a)} ({what})")
    if bad:
        raise ModelLoadError(
            "the plant drives the hand's joints only; these actuators drive something other than a hand "
            f"joint or a fixed tendon of hand joints: {', '.join(bad)}. Remove them from the model"
        )
    return out


def require_motors(mj: mujoco.MjModel, actuators: Sequence[int]) -> None:
    """Raise a :class:`ModelLoadError` naming the actuators that are not torque motors."""
    bad = []
    for a in actuators:
        if not is_motor(mj, a):
            gain = mujoco.mjtGain(int(mj.actuator_gaintype[a])).name[7:].lower()
            bias = mujoco.mjtBias(int(mj.actuator_biastype[a])).name[7:].lower()
            dyn = mujoco.mjtDyn(int(mj.actuator_dyntype[a])).name[6:].lower()
            bad.append(f"{_actuator_name(mj, a)} (gain {gain}, bias {bias}, dynamics {dyn})")
    if bad:
        raise ModelLoadError(
            "torque control needs motor actuators (force = gain * ctrl): a position or velocity servo adds "
            f"its own feedback to the controller's torque. Not motors: {', '.join(bad)}. Pass "
            "replace_actuators='motor' to drive the same joints and tendons with motors (ctrlrange from "
            "their force limits)"
        )


def motor_ranges(mj: mujoco.MjModel, actuators: Sequence[int], dof_effort: dict[int, float]) -> np.ndarray:
    """Control bound per actuator for a replacing motor (len(actuators),) [N or N m]; inf: none.

    The actuator's force limit (``forcerange``, or ``ctrlrange`` × gain of a motor); where it
    has none, the smallest ``effort / moment`` over the dofs it drives (``dof_effort``: MuJoCo
    dof → the hand's effort limit).
    """
    force = actuator_force_limits(mj)
    moment = actuator_moments(mj)
    out = np.empty(len(actuators))
    for k, a in enumerate(actuators):
        bound = float(force[a])
        if not math.isfinite(bound):
            arms = {d: abs(float(moment[a, d])) for d in np.flatnonzero(moment[a])}
            bound = min((dof_effort.get(int(d), math.inf) / arm for d, arm in arms.items()), default=math.inf)
        out[k] = bound
    return out


def motorize_model(mj: mujoco.MjModel, actuators: Sequence[int], bounds: np.ndarray) -> None:
    """Turn ``actuators`` of a compiled model into motors in place (same transmission and gear)."""
    for a, bound in zip(actuators, bounds, strict=True):
        mj.actuator_gaintype[a] = int(mujoco.mjtGain.mjGAIN_FIXED)
        mj.actuator_gainprm[a] = 0.0
        mj.actuator_gainprm[a, 0] = 1.0
        mj.actuator_biastype[a] = int(mujoco.mjtBias.mjBIAS_NONE)
        mj.actuator_biasprm[a] = 0.0
        mj.actuator_dyntype[a] = int(mujoco.mjtDyn.mjDYN_NONE)
        limited = math.isfinite(bound)
        mj.actuator_ctrllimited[a] = int(limited)
        mj.actuator_ctrlrange[a] = [-bound, bound] if limited else [0.0, 0.0]


def motorize_spec(spec: mujoco.MjSpec, actuators: Sequence[int], bounds: np.ndarray) -> None:
    """The same as :func:`motorize_model` on the spec the model was compiled from (same order)."""
    specs = list(spec.actuators)
    for a, bound in zip(actuators, bounds, strict=True):
        act = specs[a]
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm = [1.0] + [0.0] * 9
        act.biastype = mujoco.mjtBias.mjBIAS_NONE
        act.biasprm = [0.0] * 10
        act.dyntype = mujoco.mjtDyn.mjDYN_NONE
        limited = math.isfinite(bound)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE if limited else mujoco.mjtLimited.mjLIMITED_FALSE
        act.ctrlrange = [-bound, bound] if limited else [0.0, 0.0]


def control_bounds(mj: mujoco.MjModel, actuators: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """The commands each motor accepts without MuJoCo clipping them: ``ctrlrange`` ∩ ``forcerange``/gain."""
    ids = np.asarray(actuators, dtype=int)
    lo = np.where(mj.actuator_ctrllimited[ids] > 0, mj.actuator_ctrlrange[ids, 0], -np.inf)
    hi = np.where(mj.actuator_ctrllimited[ids] > 0, mj.actuator_ctrlrange[ids, 1], np.inf)
    gain = mj.actuator_gainprm[ids, 0]
    forced = (mj.actuator_forcelimited[ids] > 0) & (gain > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        flo = np.where(forced, mj.actuator_forcerange[ids, 0] / gain, -np.inf)
        fhi = np.where(forced, mj.actuator_forcerange[ids, 1] / gain, np.inf)
    return np.maximum(lo, flo), np.minimum(hi, fhi)
