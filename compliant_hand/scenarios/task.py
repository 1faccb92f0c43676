"""Task: a scenario compiled into a MuJoCo scene with its hand, reference and events."""

from __future__ import annotations

import mujoco
import numpy as np

from compliant_hand.exceptions import UnknownNameError
from compliant_hand.hand_model import HandModel
from compliant_hand.scenarios.demonstrator import (
    Reference,
    finger_joints,
    finger_of_tip,
    resolve_keyframes,
)
from compliant_hand.scenarios.scenario import ScenarioError, ScenarioSpec
from compliant_hand.sim import Contact, HandSim, build_scene


class Task:
    """One scenario, ready to run: the hand, the plant, the reference, the scripted events.

    Args:
        spec: the validated scenario.
        hand: the hand to run it with (default: the project's Shadow hand). Its gravity is
            set to the scenario's mounting (the model is changed in place).
        coupling: plant actuation, ``"none"`` (every joint torque-controlled) or ``"j0"``
            (Shadow hand: J1 + J2 of each finger through one tendon motor).

    Attributes:
        hand: the Pinocchio model (gravity set to the scenario's mounting).
        sim: the MuJoCo plant with the task's objects.
        finger_bodies: finger label (``"FF"``, ``"TH"``, ...) -> MuJoCo body id of the link
            that carries its fingertip frame (the distal phalanx).
        reference: the clean demonstrator reference q_ref(t).
        q0: the hand's initial configuration (nv,) [rad].
    """

    def __init__(self, spec: ScenarioSpec, *, hand: HandModel | None = None, coupling: str = "none"):
        self.spec = spec
        self.coupling = coupling
        if hand is None:
            hand = HandModel.shadow_hand(gravity=spec.gravity)
        else:
            hand.set_gravity(spec.gravity)
        self.hand = hand
        q0 = self.hand.neutral()
        for name, value in spec.initial_pose.items():
            try:
                q0[self.hand.joint_index(name)] = value
            except UnknownNameError as exc:
                raise ScenarioError(spec.path, f"hand.initial_pose.{name}", str(exc)) from None
        self.q0 = np.clip(q0, self.hand.lower, self.hand.upper)
        try:
            fixed = {j: float(self.q0[self.hand.joint_index(j)]) for j in spec.fixed_joints}
        except UnknownNameError as exc:
            raise ScenarioError(spec.path, "hand.fixed_joints", str(exc)) from None
        model = build_scene(self.hand, spec.scene_xml(), coupling=coupling, fixed_joints=fixed)
        self.sim = HandSim(self.hand, model)
        model = self.sim.model
        self.object_ids = []
        for name in spec.objects:
            body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            if body_id < 0:
                bodies = [model.body(i).name for i in range(model.nbody)]
                raise ScenarioError(
                    spec.path, "objects", f"no body {name!r} in {spec.scene_path.name}; bodies: {bodies}"
                )
            self.object_ids.append(body_id)
        hand_bodies = {model.body(i).name for i in range(model.nbody)} & set(self._hand_link_names())
        self.hand_body_ids = np.array(
            sorted(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in hand_bodies)
        )
        self._is_hand_body = np.zeros(model.nbody, dtype=bool)
        self._is_hand_body[self.hand_body_ids] = True
        self._body_names = [model.body(i).name for i in range(model.nbody)]
        self._geom_names = [model.geom(i).name or f"geom{i}" for i in range(model.ngeom)]
        self.finger_bodies = self._finger_bodies()
        self._wrench = np.zeros(6)
        self._support_geoms = {}
        for event in spec.events:
            body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, event.remove_support)
            if body_id < 0:
                raise ScenarioError(
                    spec.path, "events.remove_support", f"no body {event.remove_support!r} in the scene"
                )
            self._support_geoms[event.remove_support] = np.flatnonzero(model.geom_bodyid == body_id)
        self._contype0 = model.geom_contype.copy()
        self._conaffinity0 = model.geom_conaffinity.copy()
        self._rgba0 = model.geom_rgba.copy()

        self.reset()
        positions = {
            n: self.sim.data.xpos[i].copy() for n, i in zip(spec.objects, self.object_ids, strict=True)
        }
        times, poses, self.ik_residuals = resolve_keyframes(spec, self.hand, positions)
        self.reference = Reference(times, poses)
        perturbed = np.zeros(self.hand.nv, dtype=bool)
        for finger in spec.fingers:
            perturbed[finger_joints(self.hand, finger)] = True
        self.perturbed_joints = perturbed
        self._done_events: set[int] = set()

    def _hand_link_names(self) -> list[str]:
        return [f.name for f in self.hand.model.frames]

    def _finger_bodies(self) -> dict[str, int]:
        """Finger label -> MuJoCo body moved by the joint that carries the finger's tip frame."""
        pin_model, model = self.hand.model, self.sim.model
        out = {}
        for tip in self.hand.tip_frames:
            joint = pin_model.names[pin_model.frames[pin_model.getFrameId(tip)].parentJoint]
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
            if jid >= 0:
                out[finger_of_tip(tip)] = int(model.jnt_bodyid[jid])
        return out

    def reset(self) -> None:
        """Restore the initial scene (objects, supports) and the hand at ``q0`` at rest."""
        model = self.sim.model
        model.geom_contype[:] = self._contype0
        model.geom_conaffinity[:] = self._conaffinity0
        model.geom_rgba[:] = self._rgba0
        self._done_events = set()
        self.sim.reset(self.q0)

    def apply_events(self, t: float) -> list[str]:
        """Fire the scripted events due at time ``t``; return the names of those fired now."""
        fired = []
        model = self.sim.model
        for k, event in enumerate(self.spec.events):
            if k in self._done_events or t < event.t:
                continue
            geoms = self._support_geoms[event.remove_support]
            model.geom_contype[geoms] = 0
            model.geom_conaffinity[geoms] = 0
            model.geom_rgba[geoms, 3] = 0.15
            self._done_events.add(k)
            fired.append(event.remove_support)
        return fired

    def object_poses(self) -> np.ndarray:
        """World position and quaternion (w, x, y, z) of each scenario object (n_obj, 7)."""
        d = self.sim.data
        return np.hstack([d.xpos[self.object_ids], d.xquat[self.object_ids]])

    def joint_value(self, joint: str) -> float:
        """Position of a scene joint (a door hinge, a cap) [rad]."""
        model = self.sim.model
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        if jid < 0:
            raise ScenarioError(self.spec.path, "success.joint", f"no joint {joint!r} in the scene")
        return float(self.sim.data.qpos[model.jnt_qposadr[jid]])

    def hand_object_contacts(self) -> list[Contact]:
        """Active contacts between a hand body and a non-hand body, hand link first.

        ``body1`` is the hand link, ``body2`` what it touches (object or scenery); ``force``
        is the force on body2 from the hand (world frame, from ``mj_contactForce``), so
        ``-force`` acts on the hand; ``normal`` points from the hand into the other body.
        """
        model, data = self.sim.model, self.sim.data
        if data.ncon == 0:
            return []
        contact = data.contact
        geoms = contact.geom  # (ncon, 2)
        bodies = model.geom_bodyid[geoms]
        is_hand = self._is_hand_body[bodies]
        selected = np.flatnonzero((is_hand[:, 0] != is_hand[:, 1]) & (contact.efc_address >= 0))
        if selected.size == 0:
            return []
        local = np.empty((selected.size, 3))  # normal, tangent1, tangent2 components
        wrench = self._wrench
        for k, i in enumerate(selected):
            mujoco.mj_contactForce(model, data, int(i), wrench)
            local[k] = wrench[:3]
        frames = contact.frame[selected].reshape(-1, 3, 3)  # rows: normal, tangents (world)
        world = np.einsum("kji,kj->ki", frames, local)  # force on geom2 from geom1
        hand_first = is_hand[selected, 0]
        sign = np.where(hand_first, 1.0, -1.0)[:, None]
        force = world * sign  # on the other body, from the hand
        normal = frames[:, 0, :] * sign
        pair, gpair = bodies[selected], geoms[selected]
        hand_body = np.where(hand_first, pair[:, 0], pair[:, 1]).tolist()
        other = np.where(hand_first, pair[:, 1], pair[:, 0]).tolist()
        hand_geom = np.where(hand_first, gpair[:, 0], gpair[:, 1]).tolist()
        other_geom = np.where(hand_first, gpair[:, 1], gpair[:, 0]).tolist()
        positions = contact.pos[selected]
        bn, gn = self._body_names, self._geom_names
        return [
            Contact(bn[h], bn[o], gn[hg], gn[og], p, n, f, fn, h, o)
            for h, o, hg, og, p, n, f, fn in zip(
                hand_body,
                other,
                hand_geom,
                other_geom,
                positions,
                normal,
                force,
                local[:, 0].tolist(),
                strict=True,
            )
        ]
