"""HandSim: torques in, next state out. The only place MuJoCo stepping lives."""

from __future__ import annotations

import copy
import math
from typing import Any, NamedTuple

import mujoco
import numpy as np
import numpy.typing as npt

from compliant_hand.exceptions import InvalidStateError, ModelLoadError
from compliant_hand.hand_model import HandModel, check_vector
from compliant_hand.hand_model.jit import compiled_entry, load_kernels
from compliant_hand.hand_model.mujoco_import import actuator_moments
from compliant_hand.sim.actuators import (
    check_replacement,
    control_bounds,
    hand_actuators,
    motor_ranges,
    motorize_model,
    require_motors,
)
from compliant_hand.sim.contact import Contact
from compliant_hand.sim.joint_map import JointMap
from compliant_hand.sim.scene import DEFAULT_TIMESTEP, build_hand_spec, no_description_error

_new_state = tuple.__new__  # a HandState without NamedTuple.__new__'s extra call (hot path)
_ND, _F64 = np.ndarray, np.dtype(np.float64)


class HandState(NamedTuple):
    """Hand joint state in Pinocchio order.

    Attributes:
        q: joint positions (nv,) [rad].
        v: joint velocities (nv,) [rad/s].
        t: simulation time [s].
    """

    q: np.ndarray
    v: np.ndarray
    t: float


class HandSim:
    """A MuJoCo plant of a :class:`HandModel`, indexed in Pinocchio order.

    The hand's actuators are found by what they drive (a hand joint, or a fixed tendon of
    hand joints), whatever their names; the transmission matrix B (nv × nu, gear and gain
    included) maps their commands to joint torques, and :meth:`step` solves τ = B·ctrl in
    the least-squares sense (coupled tendons, unactuated joints).

    Args:
        hand: the Pinocchio-side hand (joint order, limits, armature, tip frames).
        mj_model: a compiled model holding the hand (and possibly task objects); it is used
            as it is (copied first when ``replace_actuators`` changes it). ``None`` builds
            the plant from ``hand.description``: :func:`build_hand_spec` for a URDF or MJCF
            file, a copy of the compiled model for :meth:`HandModel.from_mujoco`.
        coupling: passed to :func:`build_hand_spec` when ``mj_model`` is ``None``.
        timestep: passed to :func:`build_hand_spec` when ``mj_model`` is ``None`` [s].
        prefix: name prefix of the hand's joints/bodies/actuators inside ``mj_model``.
        replace_actuators: ``"motor"`` replaces position/velocity actuators by motors on
            the same joints and tendons (``ctrlrange`` from their force limits).

    Raises:
        ModelLoadError: no description to build from (a bare ``pinocchio.Model``), an
            actuator that drives something other than the hand, non-motor actuators without
            ``replace_actuators="motor"``, no hand actuator, a fingertip frame MuJoCo lacks.
        JointMapError: the MuJoCo and Pinocchio joint lists differ (both printed).
    """

    def __init__(
        self,
        hand: HandModel,
        mj_model: mujoco.MjModel | None = None,
        *,
        coupling: str = "none",
        timestep: float = DEFAULT_TIMESTEP,
        prefix: str = "",
        replace_actuators: str | None = None,
    ):
        check_replacement(replace_actuators)
        self.hand = hand
        desc = hand.description
        if mj_model is None and desc is not None and desc.kind == "mujoco":
            mj_model = copy.deepcopy(desc.mj_model)
            joints = [mj_model.joint(n).id for n in hand.joint_names]
            mj_model.dof_armature[mj_model.jnt_dofadr[joints]] = hand.armature
        elif mj_model is None:
            if desc is None:
                raise no_description_error(hand)
            spec = build_hand_spec(
                hand, coupling=coupling, timestep=timestep, replace_actuators=replace_actuators
            )
            mj_model = spec.compile()
            replace_actuators = None  # done in the spec
        elif replace_actuators is not None:
            mj_model = copy.deepcopy(mj_model)
        self.joint_map = JointMap(
            hand.joint_names, mj_model, prefix, body_names=[f.name for f in hand.model.frames]
        )
        self._actuator_ids = np.array(hand_actuators(mj_model, self.joint_map.dof_index), dtype=int)
        if self._actuator_ids.size == 0:
            raise ModelLoadError(
                "MuJoCo model has no actuator on the hand's joints or tendons (a plant needs motors)"
            )
        if replace_actuators == "motor":
            effort = {
                int(d): float(e) for d, e in zip(self.joint_map.dof_index, hand.effort_limit, strict=True)
            }
            motorize_model(mj_model, self._actuator_ids, motor_ranges(mj_model, self._actuator_ids, effort))
        require_motors(mj_model, self._actuator_ids)
        self.model = mj_model
        self.data = mujoco.MjData(mj_model)
        self._tips = []  # (is_site, id) per fingertip frame
        for tip in hand.tip_frames:
            body_id = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, prefix + tip)
            site_id = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_SITE, prefix + tip)
            if body_id < 0 and site_id < 0:
                raise ModelLoadError(f"MuJoCo model has no body or site for fingertip frame {prefix + tip!r}")
            self._tips.append((body_id < 0, site_id if body_id < 0 else body_id))
        self._tip_bodies = [i for is_site, i in self._tips if not is_site]
        self.transmission = self._read_transmission()  # (nv, nu): joint torque = B @ ctrl
        self._ctrl_from_tau = np.linalg.pinv(self.transmission)  # (nu, nv)
        self.actuated = np.abs(self.transmission).sum(axis=1) > 0  # joints some actuator drives
        single = (self.transmission != 0).sum(axis=0) == 1
        self.coupling = "none" if bool(single.all()) else "j0"
        # Unit-gear motors, one per joint: index instead of a matrix product.
        self._ctrl_perm = None
        if self.coupling == "none" and self.transmission.shape[0] == self.transmission.shape[1]:
            if np.array_equal(np.abs(self.transmission), (self.transmission != 0).astype(float)):
                self._ctrl_perm = np.argmax(self.transmission, axis=0)  # ctrl[a] = tau[perm[a]]
        lo, hi = control_bounds(mj_model, self._actuator_ids)
        self._ctrl_lo = lo - 1e-12
        self._ctrl_hi = hi + 1e-12
        self._qpos0 = self.data.qpos.copy()
        self._kernels = load_kernels("compliant_hand.sim.kernels")
        self._fast_ctrl = self._kernels is not None and self._ctrl_perm is not None  # else B⁺τ in numpy
        if self._fast_ctrl:  # the kernels' packed inputs: (perm, actuator ids), (lo, hi), (qpos, dof) index
            self._perm_ids = np.stack([np.asarray(self._ctrl_perm), self._actuator_ids]).astype(np.int64)
            self._lo_hi = np.stack([self._ctrl_lo, self._ctrl_hi])
        self._state_index = np.stack([self.joint_map.qpos_index, self.joint_map.dof_index]).astype(np.int64)
        self._nv, self._shape = self.joint_map.nv, (self.joint_map.nv,)
        self._bind_data()
        kern = self._kernels
        if kern is not None:  # the kernels' entry points (numba's type dispatch skipped: fixed types)
            q, ctrl = np.zeros(self._nv), self.data.ctrl
            if self._fast_ctrl:  # τ from the caller: any strides
                self._set_ctrl = compiled_entry(
                    kern.set_ctrl, q, self._perm_ids, self._lo_hi, ctrl, any_layout=(0,)
                )
            self._read_state = compiled_entry(
                kern.read_state, self.data.qpos, self.data.qvel, self._state_index, q, q
            )
        self.reset()

    def _bind_data(self) -> None:
        """Cache the views of data.qpos, qvel, ctrl (each access builds a new array).

        MuJoCo writes them in place; a replaced ``self.data`` is noticed and re-read.
        """
        self._bound = self.data
        self._qpos, self._qvel, self._ctrl = self.data.qpos, self.data.qvel, self.data.ctrl

    def _read_transmission(self) -> np.ndarray:
        moment = actuator_moments(self.model)
        gain = self.model.actuator_gainprm[self._actuator_ids, 0]
        return (moment[np.ix_(self._actuator_ids, self.joint_map.dof_index)] * gain[:, None]).T.copy()

    # ------------------------------------------------------------------ state
    @property
    def nv(self) -> int:
        """Number of hand joints."""
        return self.joint_map.nv

    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """Simulation step [s]."""
        return float(self.model.opt.timestep)

    def reset(self, q: npt.ArrayLike | None = None, v: npt.ArrayLike | None = None) -> HandState:
        """Reset the whole simulation (objects included) and set the hand state."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self._qpos0
        if q is not None:
            self.data.qpos[self.joint_map.qpos_index] = check_vector(q, self.nv, "q")
        if v is not None:
            self.data.qvel[self.joint_map.dof_index] = check_vector(v, self.nv, "v")
        mujoco.mj_forward(self.model, self.data)
        return self.state()

    def state(self) -> HandState:
        """Current hand state (copies) in Pinocchio order."""
        if self.data is not self._bound:
            self._bind_data()
        qpos_index, dof_index = self._state_index
        return _new_state(HandState, (self._qpos[qpos_index], self._qvel[dof_index], float(self.data.time)))

    # ------------------------------------------------------------------ actuation
    def ctrl_from_torque(self, tau: np.ndarray) -> np.ndarray:
        """Actuator commands (nu,) for desired joint torques (nv,): least squares through B.

        Uncoupled: ctrl = τ. Coupled J0: the tendon command is (τ_J1 + τ_J2)/2, the
        closest torque the shared motor can apply to both joints.
        """
        if self._ctrl_perm is not None:
            return tau[self._ctrl_perm]
        return self._ctrl_from_tau @ tau

    def step(self, tau: npt.ArrayLike | None = None, nstep: int = 1) -> HandState:
        """Apply joint torques (nv,) [N m] (held for ``nstep`` steps) and advance.

        Returns the new state: new float64 (nv,) arrays, every entry finite (checked here),
        which is what :meth:`HandModel.update_trusted` asks of its inputs.

        Raises:
            InvalidStateError: a torque is non-finite or exceeds the actuator range
                (saturation belongs to the controller's safety layer, never silent here).
        """
        if self.data is not self._bound:
            self._bind_data()
        kern: Any = self._kernels
        if tau is not None:
            if not (
                self._fast_ctrl and type(tau) is _ND and tau.dtype is _F64 and tau.shape == self._shape
            ) or self._set_ctrl(tau, self._perm_ids, self._lo_hi, self._ctrl):
                self._set_ctrl_numpy(tau)  # also the errors, with their messages
        model, data = self.model, self.data
        if nstep > 0:
            mujoco.mj_step(model, data, nstep)
        if kern is not None:
            q, v = np.empty(self._nv), np.empty(self._nv)
            if self._read_state(self._qpos, self._qvel, self._state_index, q, v):
                return _new_state(HandState, (q, v, data.time))
        qpos, qvel = self._qpos, self._qvel
        if not (math.isfinite(float(qpos @ qpos)) and math.isfinite(float(qvel @ qvel))):
            raise InvalidStateError(f"simulation diverged at t={self.time:.4f} s (non-finite state)")
        return self.state()

    def _set_ctrl_numpy(self, tau: npt.ArrayLike) -> None:
        """Validate ``tau``, map it to actuator commands and write them (the reference path)."""
        tau = check_vector(tau, self.nv, "tau")
        ctrl = self.ctrl_from_torque(tau)
        if (ctrl < self._ctrl_lo).any() or (ctrl > self._ctrl_hi).any():
            over = (ctrl < self._ctrl_lo) | (ctrl > self._ctrl_hi)
            names = [self.model.actuator(int(i)).name for i in self._actuator_ids[over]]
            raise InvalidStateError(f"actuator commands outside ctrlrange for {names}: saturate first")
        self._ctrl[self._actuator_ids] = ctrl

    def applied_joint_torque(self) -> np.ndarray:
        """Torque the actuators currently apply at each hand joint (nv,) [N m]."""
        return self.data.qfrc_actuator[self.joint_map.dof_index].copy()

    # ------------------------------------------------------------------ dynamics reads (for tests)
    def mass_matrix(self) -> np.ndarray:
        """MuJoCo's dense M(q) at the current state, hand block in Pinocchio order (nv, nv)."""
        mujoco.mj_forward(self.model, self.data)
        dense = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, dense)
        return self.joint_map.matrix_from_mujoco(dense)

    def bias_force(self) -> np.ndarray:
        """MuJoCo's ``qfrc_bias`` = C(q, v) v + g(q) at the current state, Pinocchio order (nv,)."""
        mujoco.mj_forward(self.model, self.data)
        return self.joint_map.v_from_mujoco(self.data.qfrc_bias).copy()

    def set_state(self, q: npt.ArrayLike, v: npt.ArrayLike | None = None) -> None:
        """Set the hand joints without resetting the rest, then run ``mj_forward``."""
        self.data.qpos[self.joint_map.qpos_index] = check_vector(q, self.nv, "q")
        self.data.qvel[self.joint_map.dof_index] = 0.0 if v is None else check_vector(v, self.nv, "v")
        mujoco.mj_forward(self.model, self.data)

    def fingertip_positions(self) -> np.ndarray:
        """Fingertip body (or site) positions, world frame, in ``hand.tip_frames`` order (n_tips, 3) [m]."""
        if len(self._tip_bodies) == len(self._tips):
            return self.data.xpos[self._tip_bodies].copy()
        d = self.data
        return np.array([d.site_xpos[i] if is_site else d.xpos[i] for is_site, i in self._tips]).reshape(
            -1, 3
        )

    # ------------------------------------------------------------------ contacts
    def _geom_name(self, geom_id: int) -> str:
        return self.model.geom(geom_id).name or f"geom{geom_id}"

    def contacts(self) -> list[Contact]:
        """All active contacts with their world-frame positions and forces."""
        out = []
        wrench = np.zeros(6)
        for i in range(self.data.ncon):
            con = self.data.contact[i]
            if con.efc_address < 0:  # excluded or beyond margin: no force
                continue
            mujoco.mj_contactForce(self.model, self.data, i, wrench)
            frame = con.frame.reshape(3, 3)  # rows: normal, tangent1, tangent2 (world frame)
            force = frame.T @ wrench[:3]
            b1 = self.model.body(self.model.geom_bodyid[con.geom1]).name
            b2 = self.model.body(self.model.geom_bodyid[con.geom2]).name
            out.append(
                Contact(
                    b1,
                    b2,
                    self._geom_name(con.geom1),
                    self._geom_name(con.geom2),
                    con.pos.copy(),
                    frame[0].copy(),
                    force,
                    float(wrench[0]),
                    int(self.model.geom_bodyid[con.geom1]),
                    int(self.model.geom_bodyid[con.geom2]),
                )
            )
        return out
