"""run_episode: the one loop that wires a target source, a controller and the plant together.

One control step (1 kHz, the plant's timestep)::

    task.apply_events(t)                      # scripted scene events (support removal)
    q_des = source(t)                         # None: hold the last target, fresh=False
    hooks: q_des, (q, v) altered              # faults, disturbances
    out = controller.compute(q, v, q_des, dt) # filter, gains, model term, saturation
    hooks: tau altered
    sim.step(tau)                             # MuJoCo
    recorder.add_step()                       # every step: contact normal forces (force metrics)
    every log_every steps: task.hand_object_contacts() (the contact records), record,
        observers.sample(...), pacer.wait()

The torque checks (non-finite, out of limit, saturated steps, peak |τ|) run on chunks of
steps. The same loop serves the campaigns (no pacer: as fast as it can) and live
teleoperation (a wall-clock :class:`~compliant_hand.pacing.RateLimiter` as pacer and the
meshcat viewer as an observer), so both write the same log layout (:class:`EpisodeRecorder`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from compliant_hand import metrics
from compliant_hand.controllers import Controller
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.hooks import EpisodeHook, EpisodeObserver
from compliant_hand.results import EpisodeLog
from compliant_hand.scenarios.success import task_metrics
from compliant_hand.scenarios.task import REGIONS, Task
from compliant_hand.sim import Contact
from compliant_hand.sim.buffers import GrowingArray
from compliant_hand.sim.contact import ContactForceLog
from compliant_hand.targets import ScriptedSource, TargetSource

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
        self.rows: list[tuple] = []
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

    def sample(self, t: float, q: np.ndarray, v: np.ndarray, out: Any, contacts: Sequence[Contact]) -> None:
        """Log one sample: the state, the controller output, objects, task joint, contacts."""
        task, log = self.task, self._log
        if self.joint and self._joint_adr is None:
            self._joint_adr = task.joint_address(self.joint)
        data = task.sim.data
        i = log["t"].n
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
        for grow, value in zip(log.values(), values, strict=True):
            buf = grow.room()
            if value is not None:
                buf[i] = value
            grow.n = i + 1
        task.object_poses(out=log["objects"].data[i])
        if contacts:
            rot = data.xmat[self.obj_id].reshape(3, 3)
            org = data.xpos[self.obj_id]
            region, is_object = task.body_region, task.is_object
            for c in contacts:
                pos = c.position
                self.rows.append(
                    (
                        t,
                        c.body1_id,
                        c.body2_id,
                        *pos,
                        *(rot.T @ (pos - org)),
                        c.normal_force,
                        *(-c.force),
                        region[c.body1_id],
                        float(is_object[c.body2_id]),
                    )
                )

    def arrays(self) -> dict[str, np.ndarray]:
        """The log as arrays (copies; empty arrays of the right shape when nothing was logged)."""
        order = ("force_object", "force_scenery", *LOG_KEYS)
        arrays = {k: self._log[k].view().copy() for k in order}
        cons = np.asarray(self.rows, dtype=float).reshape(-1, 15)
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


class _TorqueChecks:
    """The per-step torque checks of :func:`run_episode`, done on chunks of steps at once.

    A step is *non-finite* if an entry of τ is, *out of limit* if ``|τ| > effort + 1e-12``
    somewhere, *saturated* if the controller clipped a joint; ``peak`` is the largest |τ|
    (steps whose τ holds a NaN do not count, as ``max(peak, nan)`` keeps ``peak``).
    """

    CHUNK = 1024

    def __init__(self, effort: np.ndarray):
        self.limit, self.n, self.peak = effort + 1e-12, 0, 0.0
        self.tau, self.sat = np.empty((self.CHUNK, effort.size)), np.empty((self.CHUNK, effort.size), bool)
        self.nonfinite = self.out_of_limit = self.saturated_steps = 0

    def add(self, tau: np.ndarray, saturated: np.ndarray) -> None:
        n = self.n
        try:
            self.tau[n] = tau
            self.sat[n] = saturated
        except (ValueError, TypeError):  # not an (nv,) array: check this step on its own
            self.flush()
            self._check(np.atleast_2d(np.asarray(tau, float)), np.atleast_2d(np.asarray(saturated, bool)))
            return
        self.n = n + 1
        if self.n == self.CHUNK:
            self.flush()

    def flush(self) -> None:
        if self.n:
            self._check(self.tau[: self.n], self.sat[: self.n])
            self.n = 0

    def _check(self, tau: np.ndarray, sat: np.ndarray) -> None:
        mag = np.abs(tau)
        self.nonfinite += int(np.count_nonzero(~np.isfinite(tau).all(axis=1)))
        self.out_of_limit += int(np.count_nonzero((mag > self.limit).any(axis=1)))
        self.saturated_steps += int(np.count_nonzero(sat.any(axis=1)))
        row_max = mag.max(axis=1)
        row_max = row_max[~np.isnan(row_max)]
        if row_max.size:
            self.peak = max(self.peak, float(row_max.max()))


def run_episode(
    task: Task,
    controller: Controller,
    source: TargetSource | None = None,
    *,
    seed: int = 0,
    hooks: Sequence[EpisodeHook] = (),
    observers: Sequence[EpisodeObserver] = (),
    pacer: Any = None,
    duration: float | None = None,
    log_every: int = LOG_EVERY,
    stop_on_interrupt: bool = False,
    on_step: Callable[[int, float], None] | None = None,
) -> EpisodeLog:
    """Run one episode of ``task`` with ``controller``; deterministic for a given seed (no pacer).

    Args:
        task: the compiled scenario (reset here).
        controller: any :class:`~compliant_hand.controllers.Controller` built for ``task.hand``
            (reset here to ``task.q0``).
        source: the target source (:mod:`compliant_hand.targets`); default the scripted
            demonstrator stream for ``seed``. It is reset here and closed at the end.
        seed: the trial seed: the default source's noise, the hooks (hook k is reset with
            ``seed * 1000 + k``), written into the metadata.
        hooks: faults or disturbances applied to the target, the sensed state and the
            torque, in order (:class:`~compliant_hand.hooks.EpisodeHook`).
        observers: told of the start, of every logged sample and of the end
            (:class:`~compliant_hand.hooks.EpisodeObserver`, e.g. the meshcat viewer).
        pacer: paces the loop to a clock: ``pacer.wait()`` is called once per logged sample
            and ``pacer.stats()`` written into ``meta["realtime"]``
            (:class:`~compliant_hand.pacing.RateLimiter`); None runs as fast as possible.
        duration: simulated time [s] (default the scenario's).
        log_every: control steps between logged samples (> 0).
        stop_on_interrupt: on Ctrl-C (KeyboardInterrupt) stop after the current step and
            return what was recorded (``meta["interrupted"]`` is True); otherwise re-raise.
        on_step: called as ``on_step(k, t)`` after every control step (tests, progress).

    Returns:
        The :class:`~compliant_hand.results.EpisodeLog`: arrays, metadata and metrics
        (tracking, contact forces, the task's own metrics, torque safety counts).
    """
    if isinstance(source, (int, np.integer)):
        raise InvalidParameterError(
            "run_episode(task, controller, source, *, seed=...): seed is keyword-only"
        )
    if not (isinstance(log_every, (int, np.integer)) and log_every > 0):
        raise InvalidParameterError(f"log_every must be a positive integer, got {log_every!r}")
    spec, sim, hand = task.spec, task.sim, task.hand
    duration = spec.duration if duration is None else float(duration)
    if not duration >= 0:
        raise InvalidParameterError(f"duration must be >= 0 [s], got {duration!r}")
    task.reset()
    controller.reset(task.q0)
    if source is None:
        source = ScriptedSource(task, seed)
    source.reset()
    for k, hook in enumerate(hooks):
        hook.reset(seed * 1000 + k)
    dt = sim.timestep
    n_steps = int(round(duration / dt))
    recorder = EpisodeRecorder(task, n_steps, log_every)
    torques = _TorqueChecks(hand.effort_limit)
    for obs in observers:
        obs.start(task)
    if pacer is not None:
        pacer.restart()

    q_des = task.q0.copy()
    state = sim.state()
    contacts: list[Contact] = []
    add_step = recorder.contact_forces.add_step  # (EpisodeRecorder.add_step, one call less)
    interrupted = False
    steps = 0
    try:
        for k in range(n_steps):
            t = k * dt
            task.apply_events(t)
            target = source(t)
            if target is None:  # no usable frame: hold the last target, not fresh
                fresh: bool | None = False
            else:
                q_des, fresh = target, None
            q_cmd, q_meas, v_meas = q_des, state.q, state.v
            for hook in hooks:
                q_cmd = hook.target(t, q_cmd)
                q_meas, v_meas = hook.sense(t, q_meas, v_meas)
            out = controller.compute(q_meas, v_meas, q_cmd, dt, fresh=fresh)
            tau = out.tau
            torques.add(tau, out.saturated)
            for hook in hooks:
                tau = hook.actuate(t, tau)
            next_state = sim.step(tau)
            steps = k + 1
            add_step()  # every step: the contacts' normal forces (force metrics)
            if k % log_every == 0:  # the full contact records at the log rate
                contacts = task.hand_object_contacts()
                sent = out._replace(tau=tau)
                recorder.sample(t, state.q, state.v, sent, contacts)
                for obs in observers:
                    obs.sample(t, task, sent, contacts)
            state = next_state
            if on_step is not None:
                on_step(k, t)
            if pacer is not None and steps % log_every == 0:
                pacer.wait()
    except KeyboardInterrupt:
        if not stop_on_interrupt:
            raise
        interrupted = True
    finally:
        if hasattr(source, "close"):
            source.close()

    torques.flush()
    arrays = recorder.arrays()
    meta = recorder.meta(controller, seed, source, hooks, log_every)
    meta["steps"] = steps
    meta["interrupted"] = interrupted
    meta["realtime"] = pacer.stats() if pacer is not None else None
    m: dict[str, float] = {}
    if len(arrays["t"]):
        m = recorder.metrics(arrays, meta)
        counters = meta["counters"]
        m.update(
            {
                "peak_tau": torques.peak,
                "nonfinite_torques": float(torques.nonfinite),
                "out_of_limit_torques": float(torques.out_of_limit),
                "saturated_steps": float(torques.saturated_steps),
            }
        )
        for name in ("nonfinite", "clipped", "rate_limited", "stale_events", "saturated"):
            if name in counters:  # the safety layer's counters (target filter, saturation)
                m[f"count_{name}"] = float(counters[name])
    log = EpisodeLog(arrays, meta, m)
    for obs in observers:
        obs.end(log)
    return log
