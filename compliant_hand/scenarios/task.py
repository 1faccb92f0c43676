"""Task: a scenario compiled into a MuJoCo scene with its hand, reference and events.

Every non-hand body of the scene is either an *object* (the scenario's ``objects`` and the
bodies attached to them) or *scenery* (supports, frames, bottles, static geoms of the
world). Building a task refuses (:class:`~compliant_hand.scenarios.scenario.ScenarioError`)
a hand that overlaps the scene at its initial pose, a key pose the IK cannot reach within
``demonstrator.max_residual``, and a reference that comes closer than
:data:`PATH_MARGIN` to the scenery at any 10 ms sample (the hand placed at q_ref(t),
MuJoCo's ``mj_geomDistance``); targets *inside the objects* are allowed, as a
teleoperator's are.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from compliant_hand.exceptions import UnknownNameError
from compliant_hand.hand_model import HandModel
from compliant_hand.scenarios.demonstrator import (
    Reference,
    SceneryClearance,
    finger_joints,
    finger_of_tip,
    minimum_jerk_fraction,
    resolve_keyframes,
)
from compliant_hand.scenarios.scenario import FINGERS, ScenarioError, ScenarioSpec
from compliant_hand.sim import Contact, HandSim, build_scene
from compliant_hand.sim.contact import ContactArrays, ContactReadout

#: [m] smallest hand–scenery distance allowed along the reference (every 10 ms).
PATH_MARGIN = 0.001
#: [s] spacing of the reference samples checked.
PATH_STEP = 0.01
#: Contact regions of the hand: the five fingers, then the palm (wrist and forearm too).
REGIONS = (*FINGERS, "palm")


def region_of_link(name: str) -> str:
    """Finger of a hand link (``rh_ffdistal`` -> ``FF``, ``rh_lfmetacarpal`` -> ``LF``), else ``palm``."""
    label = name.split("_", 1)[-1][:2].upper()
    return label if label in FINGERS else "palm"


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
        is_object: (nbody,) bool, True for the objects' bodies.
        scenery_ids: MuJoCo ids of the scenery bodies (non-hand, non-object, with geoms).
        body_region: (nbody,) int, index into :data:`REGIONS` of each hand link, -1 elsewhere.
        reference: the clean demonstrator reference q_ref(t).
        clearance: hand–scenery distances for any hand configuration
            (:class:`~compliant_hand.scenarios.demonstrator.SceneryClearance`).
        q0: the hand's initial configuration (nv,) [rad].

    Args (besides the above):
        check_reference: refuse a reference that comes within :data:`PATH_MARGIN` of the
            scenery (off only to inspect a scenario under construction).
    """

    def __init__(
        self,
        spec: ScenarioSpec,
        *,
        hand: HandModel | None = None,
        coupling: str = "none",
        check_reference: bool = True,
    ):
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
        self._object_index = np.array(self.object_ids, dtype=np.intp)
        hand_bodies = {model.body(i).name for i in range(model.nbody)} & set(self._hand_link_names())
        self.hand_body_ids = np.array(
            sorted(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in hand_bodies)
        )
        self._is_hand_body = np.zeros(model.nbody, dtype=bool)
        self._is_hand_body[self.hand_body_ids] = True
        self._body_names = [model.body(i).name for i in range(model.nbody)]
        self._geom_names = [model.geom(i).name or f"geom{i}" for i in range(model.ngeom)]
        self.finger_bodies = self._finger_bodies()
        self._classify_bodies()
        #: The hand contacts' normal forces every step, without Contact records (the recorder's).
        self.contact_readout = ContactReadout(
            model, self.sim.data, self._is_hand_body, self.body_region, self.is_object
        )
        self._event_bodies = [self._event_body(k, e) for k, e in enumerate(spec.events)]
        self._seals = [self._seal_id(k, seal.equality) for k, seal in enumerate(spec.seals)]
        self._contype0 = model.geom_contype.copy()
        self._conaffinity0 = model.geom_conaffinity.copy()
        self._rgba0 = model.geom_rgba.copy()
        down = np.asarray(spec.gravity, float)
        self._down = down / np.linalg.norm(down) if np.linalg.norm(down) > 0 else np.array([0, 0, -1.0])

        self._done_events: set[int] = set()
        self._settled: set[int] = set()  # finished events: supports lowered or removed
        self._quiet = False  # every event finished and every seal broken
        self.broken_seals: dict[str, float] = {}
        self.reset()
        jm = self.sim.joint_map
        qpos0 = self.sim.data.qpos.copy()
        self.clearance = SceneryClearance(
            model, qpos0, jm.qpos_index, jm.dof_index, self.hand_body_ids, self.scenery_ids
        )
        self._check_start(qpos0)
        positions = {
            n: self.sim.data.xpos[i].copy() for n, i in zip(spec.objects, self.object_ids, strict=True)
        }
        times, poses, self.ik_residuals = resolve_keyframes(spec, self.hand, positions, self.clearance)
        self.reference = Reference(times, poses)
        if check_reference:
            self._check_reference()
        perturbed = np.zeros(self.hand.nv, dtype=bool)
        for finger in spec.fingers:
            perturbed[finger_joints(self.hand, finger)] = True
        self.perturbed_joints = perturbed

    # ------------------------------------------------------------------ construction checks
    def _classify_bodies(self) -> None:
        model = self.sim.model
        objects = set(self.object_ids)
        self.is_object = np.zeros(model.nbody, dtype=bool)
        for b in range(1, model.nbody):
            a = b
            while a > 0 and a not in objects:
                a = int(model.body_parentid[a])
            self.is_object[b] = a in objects
        has_geom = np.bincount(model.geom_bodyid, minlength=model.nbody) > 0
        self.scenery_ids = np.flatnonzero(has_geom & ~self.is_object & ~self._is_hand_body)
        self.body_region = np.full(model.nbody, -1, dtype=int)
        for b in self.hand_body_ids:
            self.body_region[b] = REGIONS.index(region_of_link(self._body_names[b]))

    def _event_body(self, k: int, event) -> int:
        model = self.sim.model
        where = f"events[{k}].{event.action}"
        body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, event.body)
        if body_id < 0:
            raise ScenarioError(self.spec.path, where, f"no body {event.body!r} in the scene")
        if event.action == "lower_support" and model.body_mocapid[body_id] < 0:
            raise ScenarioError(
                self.spec.path,
                where,
                f'body {event.body!r} must be a mocap body (mocap="true") to be lowered',
            )
        return body_id

    def _seal_id(self, k: int, name: str) -> int:
        eq = mujoco.mj_name2id(self.sim.model, mujoco.mjtObj.mjOBJ_EQUALITY, name)
        if eq < 0:
            raise ScenarioError(self.spec.path, f"seals[{k}].equality", f"no equality {name!r} in the scene")
        return eq

    def _check_start(self, qpos0: np.ndarray) -> None:
        """Refuse a hand that overlaps the scene (scenery or objects) at its initial pose."""
        jm = self.sim.joint_map
        others = np.flatnonzero(self.is_object | np.isin(np.arange(self.sim.model.nbody), self.scenery_ids))
        start = SceneryClearance(
            self.sim.model, qpos0, jm.qpos_index, jm.dof_index, self.hand_body_ids, others
        )
        dist, hand_geom, other_geom = start.closest(self.q0)
        if dist < 0.0:
            raise ScenarioError(
                self.spec.path,
                "hand.initial_pose",
                f"task {self.spec.name}: at the initial pose the hand's {hand_geom} overlaps "
                f"{other_geom} by {-dist * 1000:.1f} mm",
            )

    def reference_clearance(self, step: float = PATH_STEP) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """The reference's distance to the scenery every ``step`` [s]: times, distances [m], closest pairs."""
        times = np.arange(0.0, self.spec.duration + 1e-9, step)
        dists, names = np.empty(times.size), []
        for i, t in enumerate(times):
            dist, h, o = self.clearance.closest(self.reference(float(t)))
            dists[i] = dist
            names.append(f"{h} - {o}" if h else "")
        return times, dists, names

    def _check_reference(self) -> None:
        times, dists, names = self.reference_clearance()
        i = int(np.argmin(dists)) if dists.size else 0
        if dists.size and dists[i] < PATH_MARGIN:
            keys = [f"{k.t:g}" for k in self.spec.keyframes]
            raise ScenarioError(
                self.spec.path,
                "demonstrator.keyframes",
                f"task {self.spec.name}: at t = {times[i]:.2f} s the reference brings {names[i]} "
                f"to {dists[i] * 1000:.1f} mm (needs >= {PATH_MARGIN * 1000:.0f} mm from the scenery); "
                f"key poses at t = {', '.join(keys)} s: add or move one around that time",
            )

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
        """Restore the initial scene (objects, supports, seals) and the hand at ``q0`` at rest."""
        model = self.sim.model
        model.geom_contype[:] = self._contype0
        model.geom_conaffinity[:] = self._conaffinity0
        model.geom_rgba[:] = self._rgba0
        self._done_events = set()
        self._settled = set()
        self.sim.reset(self.q0)  # mj_resetData: mocap bodies home, every equality active again
        self._quiet = self._finished()
        self.broken_seals = {}
        self._wake_up()

    def apply_events(self, t: float) -> list[str]:
        """Advance the scripted events and the seals to time ``t``; return what started or broke now.

        A ``lower_support`` event moves its mocap body along gravity on a minimum-jerk
        profile from ``t_event`` to ``t_event + duration``, at every call; a
        ``remove_support`` event turns its body's collisions off once. A seal breaks (its
        equality is deactivated for the rest of the episode) when the torque its
        constraint carried in the last step exceeds its breakaway torque.
        """
        if self._quiet or (t < self._wake and not self._live_seals):
            return []  # every event finished and no seal left, or nothing starts before _wake
        fired = []
        model, data = self.sim.model, self.sim.data
        for k, event in enumerate(self.spec.events):
            if t < event.t or k in self._settled:  # finished: running it again changes nothing
                continue
            body = self._event_bodies[k]
            if event.action == "lower_support":
                x = (t - event.t) / event.duration
                s = minimum_jerk_fraction(x)
                mocap = int(model.body_mocapid[body])
                data.mocap_pos[mocap] = model.body_pos[body] + self._down * event.distance * s
                if x >= 1.0:  # s is 1 from now on (x only grows with t)
                    self._settled.add(k)
                    self._quiet = self._finished()
                    self._wake_up()
            elif k not in self._done_events:
                geoms = np.flatnonzero(model.geom_bodyid == body)
                model.geom_contype[geoms] = 0
                model.geom_conaffinity[geoms] = 0
                model.geom_rgba[geoms, 3] = 0.15
                self._settled.add(k)
                self._quiet = self._finished()
                self._wake_up()
            if k not in self._done_events:
                self._done_events.add(k)
                fired.append(event.body)
        for seal, eq in zip(self.spec.seals, self._seals, strict=True):
            if not data.eq_active[eq]:
                continue
            rows = (data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (
                data.efc_id[: data.nefc] == eq
            )
            torque = float(np.abs(data.efc_force[: data.nefc][rows]).max(initial=0.0))
            if torque > seal.breakaway_torque:
                data.eq_active[eq] = 0
                self.broken_seals[seal.equality] = t
                fired.append(seal.equality)
                self._quiet = self._finished()
                self._wake_up()
        return fired

    def _wake_up(self) -> None:
        """The earliest start of an unfinished event (:meth:`apply_events` skips the steps before it)."""
        starts = [e.t for k, e in enumerate(self.spec.events) if k not in self._settled]
        self._wake = min(starts, default=math.inf)
        self._live_seals = any(self.sim.data.eq_active[eq] for eq in self._seals)

    def _finished(self) -> bool:
        """Every event finished and every seal broken: :meth:`apply_events` has nothing left to do."""
        data = self.sim.data
        return len(self._settled) == len(self.spec.events) and not any(
            data.eq_active[eq] for eq in self._seals
        )

    def object_poses(self, out: np.ndarray | None = None) -> np.ndarray:
        """World position and quaternion (w, x, y, z) of each scenario object (n_obj, 7) (into ``out``)."""
        d = self.sim.data
        if out is None:
            return np.hstack([d.xpos[self.object_ids], d.xquat[self.object_ids]])
        out[:, :3] = d.xpos[self._object_index]
        out[:, 3:] = d.xquat[self._object_index]
        return out

    def joint_value(self, joint: str) -> float:
        """Position of a scene joint (a door hinge, a cap) [rad]."""
        return float(self.sim.data.qpos[self.joint_address(joint)])

    def joint_address(self, joint: str) -> int:
        """Index in ``qpos`` of a scene joint (raises ScenarioError naming a missing one)."""
        model = self.sim.model
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        if jid < 0:
            raise ScenarioError(self.spec.path, "success.joint", f"no joint {joint!r} in the scene")
        return int(model.jnt_qposadr[jid])

    def hand_object_contacts(self) -> list[Contact]:
        """Active contacts between a hand body and a non-hand body, hand link first.

        ``body1`` is the hand link, ``body2`` what it touches (object or scenery); ``force``
        is the force on body2 from the hand (world frame, from ``mj_contactForce``), so
        ``-force`` acts on the hand; ``normal`` points from the hand into the other body.
        """
        return self.contacts_from(self.contact_arrays())

    def contact_arrays(self) -> ContactArrays | None:
        """The hand contacts of :meth:`hand_object_contacts` as arrays (None without any)."""
        return self.contact_readout.arrays()

    def contacts_from(self, arrays: ContactArrays | None) -> list[Contact]:
        """The :class:`Contact` records of :meth:`contact_arrays`' result (names looked up)."""
        if arrays is None:
            return []
        bn, gn = self._body_names, self._geom_names
        hand_body, other, hand_geom, other_geom = (a.tolist() for a in arrays[:4])
        return [
            Contact(bn[h], bn[o], gn[hg], gn[og], p, n, f, fn, h, o)
            for h, o, hg, og, p, n, f, fn in zip(
                hand_body,
                other,
                hand_geom,
                other_geom,
                arrays.position,
                arrays.normal,
                arrays.force,
                arrays.normal_force.tolist(),
                strict=True,
            )
        ]
