"""Pinocchio ↔ MuJoCo index maps, validated by joint name at construction."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from compliant_hand.exceptions import JointMapError


class JointMap:
    """Index arrays that take MuJoCo's hand joints to Pinocchio order and back.

    ``qpos[qpos_index]`` is the hand configuration in Pinocchio order, ``qvel[dof_index]``
    its velocity, and ``M_mj[np.ix_(dof_index, dof_index)]`` the mass matrix in Pinocchio
    order. The MuJoCo model may hold more joints (task objects); only the hand's are mapped.

    Args:
        joint_names: the hand's joints in Pinocchio order.
        mj_model: the compiled MuJoCo model.
        prefix: name prefix of the hand's joints in the MuJoCo model (when the hand was
            attached into a scene with one).
        body_names: the hand's body (frame) names; when given, a MuJoCo joint on one of
            these bodies that the hand lacks is an error too (a hand whose two joint lists
            differ, not a task object's joint).

    Raises:
        JointMapError: a joint is missing in MuJoCo, is not one-DoF, or the MuJoCo hand has
            joints the hand model lacks; the message prints both joint lists.
    """

    def __init__(
        self,
        joint_names: Sequence[str],
        mj_model: mujoco.MjModel,
        prefix: str = "",
        *,
        body_names: Sequence[str] | None = None,
    ):
        self.joint_names = tuple(joint_names)
        mj_names = [mj_model.joint(i).name for i in range(mj_model.njnt)]
        hinge_like = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        mj_hand = [
            n
            for i, n in enumerate(mj_names)
            if int(mj_model.jnt_type[i]) in hinge_like and n.startswith(prefix)
        ]
        stripped = [n[len(prefix) :] for n in mj_hand]
        missing = [n for n in self.joint_names if n not in stripped]
        if missing:
            raise JointMapError(
                "Pinocchio", self.joint_names, "MuJoCo", stripped, f"joints missing in MuJoCo: {missing}"
            )
        if body_names is not None:
            bodies = {prefix + b for b in body_names}
            known = set(self.joint_names)
            extra = [
                n[len(prefix) :]
                for i, n in enumerate(mj_names)
                if n.startswith(prefix)
                and n[len(prefix) :] not in known
                and mj_model.body(int(mj_model.jnt_bodyid[i])).name in bodies
            ]
            if extra:
                hand_joints = [n for n in stripped if n in known or n in extra]
                raise JointMapError(
                    "Pinocchio",
                    self.joint_names,
                    "MuJoCo",
                    hand_joints,
                    f"joints of the hand's bodies missing in the Pinocchio model: {extra}",
                )
        ids = [mj_model.joint(prefix + n).id for n in self.joint_names]
        self.joint_ids = np.array(ids, dtype=int)
        self.qpos_index = mj_model.jnt_qposadr[self.joint_ids].copy()
        self.dof_index = mj_model.jnt_dofadr[self.joint_ids].copy()
        self.mj_names = tuple(mj_hand)
        self.prefix = prefix

    @property
    def nv(self) -> int:
        """Number of mapped joints."""
        return len(self.joint_names)

    def q_from_mujoco(self, qpos: np.ndarray) -> np.ndarray:
        """Hand configuration in Pinocchio order (nv,) from MuJoCo's qpos."""
        return qpos[self.qpos_index]

    def v_from_mujoco(self, qvel: np.ndarray) -> np.ndarray:
        """Hand velocity (or any dof vector, e.g. qfrc_bias) in Pinocchio order (nv,)."""
        return qvel[self.dof_index]

    def matrix_from_mujoco(self, dense: np.ndarray) -> np.ndarray:
        """A (mj nv × mj nv) dof matrix restricted to the hand, in Pinocchio order (nv, nv)."""
        return dense[np.ix_(self.dof_index, self.dof_index)]
