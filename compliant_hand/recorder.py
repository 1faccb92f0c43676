"""EpisodeRecorder: what one episode logs (time series, contact rows, every step's contact forces).

:func:`~compliant_hand.rollout.run_episode` and the Gymnasium environment record through
it, so every episode file has the same layout (:data:`LOG_KEYS` plus the contact rows);
its :meth:`~EpisodeRecorder.metrics` computes the tracking, force and task metrics.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from compliant_hand import metrics
from compliant_hand.controllers import Controller
from compliant_hand.scenarios.success import task_metrics
from compliant_hand.scenarios.task import REGIONS, Task
from compliant_hand.sim import Contact
from compliant_hand.sim.buffers import GrowingArray
from compliant_hand.sim.contact import ContactArrays, ContactForceLog

LOG_EVERY = 10  # control steps between logged samples

LOG_KEYS = (
    "t",
    "q",
    "v",
    "q_des",
    "q_ref",
    "tau",
    "stiffness",
    "damping",
    "feedforward",
    "cost",
    "objects",
    "task_joint",
)


class EpisodeRecorder:
    """Collects one episode's logged time series, contact rows and contact forces.

    The log holds the arrays of :data:`LOG_KEYS` (one row per logged sample) plus one row
    per hand contact at each logged sample: ``contact_t`` [s], ``contact_body`` (hand
    link, MuJoCo body id), ``contact_region`` (its finger: index into
    ``meta["contact_regions"]`` = TH, FF, MF, RF, LF, palm), ``contact_other`` (the touched
    body), ``contact_on_object`` (1: an object, 0: scenery), ``contact_pos`` (world [m]),
    ``contact_pos_obj`` (in the first object's frame [m]), ``contact_force`` (normal force
    [N]) and ``contact_fvec`` (force on the hand link, world frame [N]); body names are in
    ``meta["body_names"]``. ``force_object`` and ``force_scenery`` (T, 6) hold, at each
    logged sample, each region's summed normal force on the objects and on the scenery [N].

    Every control step (not only the logged ones) feeds the force metrics
    (:meth:`metrics`): per region and step, the normal forces of its contacts with the
    objects, and with the scenery, are summed. :meth:`add_step` reads them from the plant
    (``task.contact_readout``: normal forces only, no :class:`Contact` records);
    :meth:`add_contacts` takes them from contact records. Everything is written into
    preallocated arrays (sized for ``steps`` control steps, grown if more come).
    """

    def __init__(self, task: Task, steps: int = 0, log_every: int = LOG_EVERY):
        self.task = task
        self.joint = task.spec.success.get("joint")
        self._joint_adr: int | None = None
        self.obj_id = task.object_ids[0]
        nv, n_obj, n_reg = task.hand.nv, len(task.object_ids), len(REGIONS)
        shapes = {"t": (), "cost": (), "task_joint": (), "objects": (n_obj, 7)}
        samples = steps // log_every + 1
        self._log = {k: GrowingArray(shapes.get(k, (nv,)), samples) for k in LOG_KEYS}
        self._log["force_object"] = GrowingArray((n_reg,), samples)
        self._log["force_scenery"] = GrowingArray((n_reg,), samples)
        self._grows = tuple(self._log.values())  # in the order of sample()'s values
        self.rows: list[np.ndarray] = []  # per sample with contacts: (n, 15) (see arrays())
        dt = task.sim.timestep
        self.contact_forces = ContactForceLog(
            task.contact_readout, task.body_region, task.is_object, n_reg, dt, steps
        )

    @property
    def logs(self) -> dict[str, np.ndarray]:
        """The logged samples so far (views), by key."""
        return {k: g.view() for k, g in self._log.items()}

    @property
    def forces(self) -> np.ndarray:
        """Every hand contact's normal force, at every step, in order [N]."""
        return self.contact_forces.forces

    @property
    def region_forces(self) -> np.ndarray:
        """Per step (2, 6): each region's summed normal force on the objects, on the scenery [N]."""
        return self.contact_forces.region_forces

    @property
    def step_times(self) -> np.ndarray:
        """The time of each accounted step [s]."""
        return self.contact_forces.step_times

    def add_step(self) -> None:
        """Account this step's hand-contact normal forces, read from the plant (no records built)."""
        self.contact_forces.add_step()

    def add_contacts(self, contacts: Sequence[Contact], t: float | None = None) -> None:
        """Account the normal forces of this step's hand contacts (by region, object vs scenery)."""
        self.contact_forces.add_contacts(contacts, t)

    def sample(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        out: Any,
        contacts: ContactArrays | Sequence[Contact] | None,
    ) -> None:
        """Log one sample: the state, the controller output, objects, task joint, contacts.

        ``contacts``: this step's hand contacts, as :meth:`Task.contact_arrays` gives them
        or as :class:`Contact` records (:meth:`Task.hand_object_contacts`).
        """
        task, log = self.task, self._log
        if self.joint and self._joint_adr is None:
            self._joint_adr = task.joint_address(self.joint)
        data = task.sim.data
        grows = self._grows
        i = grows[0].n
        if i == len(grows[0].data):  # every key has the same number of rows
            for grow in grows:
                grow.room()
        values = (
            t,
            q,
            v,
            out.q_des,
            task.reference(t),
            out.tau,
            out.stiffness,
            out.damping,
            out.feedforward,
            out.cost,
            None,  # objects: written in place below
            float(data.qpos[self._joint_adr]) if self.joint else 0.0,
            self.contact_forces.current[0],
            self.contact_forces.current[1],
        )
        for grow, value in zip(grows, values, strict=True):
            if value is not None:
                grow.data[i] = value
            grow.n = i + 1
        task.object_poses(out=log["objects"].data[i])
        if contacts is not None and not isinstance(contacts, ContactArrays):
            contacts = ContactArrays.from_contacts(contacts)
        if contacts is not None:
            rot = data.xmat[self.obj_id].reshape(3, 3)
            org = data.xpos[self.obj_id]
            hand, other = contacts.hand_body, contacts.other_body
            rows = np.empty((len(hand), 15))
            rows[:, 0] = t
            rows[:, 1] = hand
            rows[:, 2] = other
            rows[:, 3:6] = contacts.position
            np.matmul(contacts.position - org, rot, out=rows[:, 6:9])  # in the object's frame
            rows[:, 9] = contacts.normal_force
            np.negative(contacts.force, out=rows[:, 10:13])  # on the hand link
            rows[:, 13] = task.body_region[hand]
            rows[:, 14] = task.is_object[other]
            self.rows.append(rows)

    def arrays(self) -> dict[str, np.ndarray]:
        """The log as arrays (copies; empty arrays of the right shape when nothing was logged)."""
        order = ("force_object", "force_scenery", *LOG_KEYS)
        arrays = {k: self._log[k].view().copy() for k in order}
        cons = np.concatenate(self.rows) if self.rows else np.empty((0, 15))
        arrays.update(
            contact_t=cons[:, 0],
            contact_body=cons[:, 1].astype(int),
            contact_other=cons[:, 2].astype(int),
            contact_pos=cons[:, 3:6],
            contact_pos_obj=cons[:, 6:9],
            contact_force=cons[:, 9],
            contact_fvec=cons[:, 10:13],
            contact_region=cons[:, 13].astype(int),
            contact_on_object=cons[:, 14].astype(int),
        )
        return arrays

    def meta(
        self, controller: Controller, seed: int, source: Any, hooks: Sequence[Any], log_every: int
    ) -> dict:
        """The metadata every result file carries (task, controller and its parameters, seed, source)."""
        task = self.task
        sim = task.sim
        names = [sim.model.body(i).name for i in range(sim.model.nbody)]
        return {
            "task": task.spec.summary(),
            "controller": controller.name,
            "controller_params": controller.params(),
            "seed": int(seed),
            "source": getattr(source, "name", type(source).__name__),
            "source_params": source.params() if hasattr(source, "params") else {},
            "hooks": [h.params() for h in hooks],
            "coupling": task.coupling,
            "timestep": sim.timestep,
            "log_every": log_every,
            "hand": task.hand.name,
            "body_names": names,
            "hand_bodies": [names[i] for i in task.hand_body_ids],
            "object_bodies": [names[i] for i in np.flatnonzero(task.is_object)],
            "scenery_bodies": [names[i] for i in task.scenery_ids],
            "contact_regions": list(REGIONS),
            "finger_bodies": {f: names[b] for f, b in task.finger_bodies.items()},
            "joint_names": list(task.hand.joint_names),
            "perturbed_joints": task.perturbed_joints.tolist(),
            "counters": controller.counters(),
            "release_time": task.spec.release_time,
            "gravity": list(task.spec.gravity),
            "broken_seals": dict(task.broken_seals),
        }

    def metrics(self, arrays: dict[str, np.ndarray], meta: dict) -> dict[str, float]:
        """Tracking RMS, mean J_e, contact force statistics and the task's own metrics.

        Force metrics (normal forces from ``mj_contactForce``, every control step; a
        region's force is the sum over its contacts in that step):

        * ``object_force_max`` / ``object_force_mean``: the largest / the mean (over steps
          and regions in contact) force one finger or the palm exerts on the objects;
        * ``scenery_force_max`` (and ``scenery_force_max_before_release``): the same on the
          scenery (supports, frames, bottles): pushes that do no task work;
        * ``object_force_hf``: RMS of the total hand–object force minus its 50 ms moving
          average (contact oscillation) [N]; ``object_contact_chatter``: region contacts
          with an object that break and re-form within 20 ms;
        * ``max_contact_force`` / ``mean_contact_force``: per single contact, any body (as
          before the split).
        """
        max_f, mean_f = metrics.force_statistics(self.forces)
        m = {
            "tracking_rms": metrics.tracking_rms(arrays["q"], arrays["q_des"], self.task.perturbed_joints),
            "mean_cost": float(np.mean(arrays["cost"])) if arrays["cost"].size else 0.0,
            "max_contact_force": max_f,
            "mean_contact_force": mean_f,
        }
        m.update(self._split_forces(meta["release_time"]))
        m.update(task_metrics(self.task.spec.success, arrays, meta["release_time"], meta))
        return m

    def _split_forces(self, release_t: float | None) -> dict[str, float]:
        f = self.region_forces
        t = self.step_times
        obj, scn = f[:, 0, :], f[:, 1, :]
        touching = obj[obj > 0]
        before = t < (release_t if release_t is not None else np.inf)
        steps = max(1, int(round(0.05 / self.task.sim.timestep)))
        gap = max(1, int(round(0.02 / self.task.sim.timestep)))
        return {
            "object_force_max": float(obj.max(initial=0.0)),
            "object_force_mean": float(touching.mean()) if touching.size else 0.0,
            "scenery_force_max": float(scn.max(initial=0.0)),
            "scenery_force_max_before_release": float(scn[before].max(initial=0.0)),
            "object_force_hf": metrics.high_frequency_rms(obj.sum(axis=1), steps),
            "object_contact_chatter": float(metrics.short_breaks(obj > 0, gap)),
        }
