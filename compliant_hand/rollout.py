"""run_episode: the single loop that wires target source, controller and plant together.

One control step (1 kHz, the plant's timestep): scripted events → target (TeachNet-like
stream) → ``controller.compute`` (filter, model terms, saturation) → ``HandSim.step``.
Forces and torques are tracked every step; the time series are logged every
``log_every`` steps (100 Hz by default).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from compliant_hand import metrics
from compliant_hand.controllers import Controller
from compliant_hand.io import atomic_save_npz, load_npz
from compliant_hand.scenarios.task import Task

LOG_EVERY = 10  # control steps between logged samples


class EpisodeHook(Protocol):
    """Something that alters one stage of the loop (a fault, a disturbance).

    Every method has a pass-through default in :class:`PassThrough`; a hook overrides the
    stages it changes. Hooks compose in order (the first one sees the clean signal).
    """

    def reset(self, seed: int) -> None:
        """Start an episode (draw the random parameters)."""

    def target(self, t: float, q_des: np.ndarray) -> np.ndarray:
        """Alter the target the controller receives (nv,) [rad]; may return NaN entries."""

    def sense(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Alter the joint state the controller measures."""

    def actuate(self, t: float, tau: np.ndarray) -> np.ndarray:
        """Alter the torque that reaches the plant (nv,) [N m]."""

    def params(self) -> dict[str, Any]:
        """JSON-serialisable description, written into the result files."""


class PassThrough:
    """Base class for hooks: every stage passes its input through unchanged."""

    name = "none"

    def reset(self, seed: int) -> None:  # noqa: D102
        pass

    def target(self, t: float, q_des: np.ndarray) -> np.ndarray:  # noqa: D102
        return q_des

    def sense(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # noqa: D102
        return q, v

    def actuate(self, t: float, tau: np.ndarray) -> np.ndarray:  # noqa: D102
        return tau

    def params(self) -> dict[str, Any]:  # noqa: D102
        return {"name": self.name}


@dataclass
class EpisodeLog:
    """Time series of one episode (arrays) plus its metadata and metrics."""

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any]
    metrics: dict[str, float] = field(default_factory=dict)

    def save(self, path: str | Path) -> Path:
        """Write an ``.npz`` atomically (metadata and metrics as a JSON string, no pickle)."""
        header = json.dumps({"meta": self.meta, "metrics": self.metrics}, default=float)
        arrays = {**self.arrays, "header": np.array(header)}
        return atomic_save_npz(path, True, **arrays)  # type: ignore[arg-type]  # keywords are arrays, not `compress`

    @classmethod
    def load(cls, path: str | Path) -> EpisodeLog:
        """Read an episode written by :meth:`save`."""
        arrays = load_npz(path)
        header = json.loads(str(arrays.pop("header")))
        return cls(arrays, header["meta"], header["metrics"])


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

    Shared by :func:`run_episode` and the live loop (:mod:`compliant_hand.teleop`), so
    both write the same log layout: the arrays of :data:`LOG_KEYS` plus ``contact_t``,
    ``contact_body``, ``contact_other``, ``contact_pos`` (world), ``contact_pos_obj``
    (object frame), ``contact_force`` (normal, N) and ``contact_fvec`` (force on the hand
    body, world frame, N).
    """

    def __init__(self, task: Task):
        self.task = task
        self.joint = task.spec.success.get("joint")
        self.obj_id = task.object_ids[0]
        self.logs: dict[str, list] = {k: [] for k in LOG_KEYS}
        self.rows: list[tuple] = []
        self.forces: list[float] = []  # every contact's normal force, at every step

    def add_contacts(self, contacts: Sequence[tuple]) -> None:
        """Account the normal forces of this step's hand-object contacts."""
        self.forces.extend(c[3] for c in contacts)

    def sample(self, t: float, q: np.ndarray, v: np.ndarray, out: Any, contacts: Sequence[tuple]) -> None:
        """Log one sample: the state, the controller output, objects, task joint, contacts."""
        task, logs = self.task, self.logs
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
            task.object_poses(),
            task.joint_value(self.joint) if self.joint else 0.0,
        )
        for key, value in zip(LOG_KEYS, values, strict=True):
            logs[key].append(np.array(value, dtype=float, copy=True))
        if contacts:
            data = task.sim.data
            rot = data.xmat[self.obj_id].reshape(3, 3)
            org = data.xpos[self.obj_id]
            for body, other, pos, fn, f_hand in contacts:
                self.rows.append((t, body, other, *pos, *(rot.T @ (pos - org)), fn, *f_hand))

    def arrays(self) -> dict[str, np.ndarray]:
        """The log as arrays (empty arrays of the right shape when nothing was logged)."""
        nv, n_obj = self.task.hand.nv, len(self.task.object_ids)
        shapes = {"objects": (0, n_obj, 7), "t": (0,), "cost": (0,), "task_joint": (0,)}
        arrays = {
            k: np.asarray(v, dtype=float) if v else np.zeros(shapes.get(k, (0, nv)))
            for k, v in self.logs.items()
        }
        cons = np.asarray(self.rows, dtype=float).reshape(-1, 13)
        arrays.update(
            contact_t=cons[:, 0],
            contact_body=cons[:, 1].astype(int),
            contact_other=cons[:, 2].astype(int),
            contact_pos=cons[:, 3:6],
            contact_pos_obj=cons[:, 6:9],
            contact_force=cons[:, 9],
            contact_fvec=cons[:, 10:13],
        )
        return arrays

    def meta(
        self, controller: Controller, seed: int, source: str, hooks: Sequence[Any], log_every: int
    ) -> dict:
        """The metadata every result file carries (task, controller and its parameters, seed, source)."""
        task = self.task
        sim = task.sim
        return {
            "task": task.spec.summary(),
            "controller": controller.name,
            "controller_params": controller.params(),
            "seed": int(seed),
            "source": source,
            "hooks": [h.params() for h in hooks],
            "coupling": task.coupling,
            "timestep": sim.timestep,
            "log_every": log_every,
            "body_names": [sim.model.body(i).name for i in range(sim.model.nbody)],
            "joint_names": list(task.hand.joint_names),
            "perturbed_joints": task.perturbed_joints.tolist(),
            "counters": controller.counters(),
            "release_time": min((e.t for e in task.spec.events), default=None),
        }

    def metrics(self, arrays: dict[str, np.ndarray], meta: dict) -> dict[str, float]:
        """Tracking RMS, mean J_e, contact force statistics and the task's own metrics."""
        max_f, mean_f = metrics.force_statistics(self.forces)
        m = {
            "tracking_rms": metrics.tracking_rms(arrays["q"], arrays["q_des"], self.task.perturbed_joints),
            "mean_cost": float(np.mean(arrays["cost"])) if arrays["cost"].size else 0.0,
            "max_contact_force": max_f,
            "mean_contact_force": mean_f,
        }
        m.update(task_metrics(self.task.spec.success, arrays, meta["release_time"], meta))
        return m


def run_episode(
    task: Task,
    controller: Controller,
    seed: int,
    *,
    log_every: int = LOG_EVERY,
    hooks: Sequence[EpisodeHook] = (),
    target_source: Any = None,
) -> EpisodeLog:
    """Run one episode of ``task`` with ``controller``; deterministic for a given seed.

    Args:
        task: the compiled scenario (reset here).
        controller: any :class:`~compliant_hand.controllers.Controller` built for ``task.hand``.
        seed: seeds the TeachNet-like perturbation (bias and noise) and the hooks.
        log_every: control steps between logged samples.
        hooks: faults or disturbances applied to the target, the sensed state and the
            torque, in order (see :class:`EpisodeHook`); each hook is reset with ``seed``.
        target_source: callable ``t -> q_des`` replacing the scripted TeachNet-like stream
            (e.g. the TeachNet image pipeline); it must have ``reset()`` if stateful.
    """
    spec, sim, hand = task.spec, task.sim, task.hand
    task.reset()
    controller.reset(task.q0)
    targets = task.teleop_targets(seed) if target_source is None else target_source
    if hasattr(targets, "reset") and target_source is not None:
        targets.reset()
    for k, hook in enumerate(hooks):
        hook.reset(seed * 1000 + k)
    dt = sim.timestep
    n_steps = int(round(spec.duration / dt))
    effort = hand.effort_limit
    recorder = EpisodeRecorder(task)
    peak_tau = 0.0
    nonfinite = out_of_limit = saturated_steps = 0

    state = sim.state()
    for k in range(n_steps):
        t = k * dt
        task.apply_events(t)
        q_des = targets(t)
        q_meas, v_meas = state.q, state.v
        for hook in hooks:
            q_des = hook.target(t, q_des)
            q_meas, v_meas = hook.sense(t, q_meas, v_meas)
        out = controller.compute(q_meas, v_meas, q_des, dt)
        tau = out.tau
        if not np.isfinite(tau).all():
            nonfinite += 1
        if (np.abs(tau) > effort + 1e-12).any():
            out_of_limit += 1
        saturated_steps += int(out.saturated.any())
        peak_tau = max(peak_tau, float(np.max(np.abs(tau))))
        for hook in hooks:
            tau = hook.actuate(t, tau)
        next_state = sim.step(tau)
        contacts = task.hand_object_contacts()
        recorder.add_contacts(contacts)
        if k % log_every == 0:
            recorder.sample(t, state.q, state.v, out._replace(tau=tau), contacts)
        state = next_state

    arrays = recorder.arrays()
    source = getattr(target_source, "name", "scripted") if target_source is not None else "scripted"
    meta = recorder.meta(controller, seed, source, hooks, log_every)
    counters = meta["counters"]
    m = recorder.metrics(arrays, meta)
    m.update(
        {
            "peak_tau": peak_tau,
            "nonfinite_torques": float(nonfinite),
            "out_of_limit_torques": float(out_of_limit),
            "saturated_steps": float(saturated_steps),
        }
    )
    for name in ("nonfinite", "clipped", "rate_limited", "stale_events", "saturated"):
        if name in counters:  # the safety layer's counters (target filter, saturation)
            m[f"count_{name}"] = float(counters[name])
    return EpisodeLog(arrays, meta, m)


def task_metrics(success: dict, arrays: dict[str, np.ndarray], release_t: float | None, meta: dict) -> dict:
    """The scenario-specific metrics and the ``success`` flag (1.0 or 0.0)."""
    kind = success["kind"]
    t = arrays["t"]
    out: dict[str, float] = {}
    if kind == "hold":
        pos = arrays["objects"][:, 0, :3]
        held = metrics.hold_time(t, pos, release_t if release_t is not None else 0.0, success["max_slip"])
        # holding also needs contact with the hand at the end (not resting on something else)
        touching = arrays["contact_t"].size and arrays["contact_t"].max() >= t[-1] - 0.05
        out["hold_time"] = held
        out["success"] = float(held >= success["min_hold_time"] and bool(touching))
    elif kind in ("door", "cap"):
        angle = arrays["task_joint"]
        name = "door_angle" if kind == "door" else "cap_angle"
        out[f"{name}_max"] = float(np.max(np.abs(angle)))
        out[f"{name}_final"] = float(angle[-1])
        out["success"] = float(out[f"{name}_max"] >= success["min_angle"])
    elif kind == "touch":
        sel = arrays["contact_t"] >= success["settle_time"]
        pts, bodies = arrays["contact_pos_obj"][sel], arrays["contact_body"][sel]
        ct = arrays["contact_t"][sel]
        out["contact_dispersion"] = metrics.contact_dispersion(pts, bodies)
        out["slip_events"] = float(
            metrics.slip_events(ct, pts, bodies, success["slip_threshold"], success["slip_window"])
        )
        names = meta["body_names"]
        n_samples = max(1, int(np.sum(t >= success["settle_time"])))
        fractions = []
        for finger in success["fingers"]:
            body = f"rh_{finger.lower()}distal"
            hit = {tc for tc, b in zip(ct, bodies, strict=True) if names[int(b)] == body}
            fractions.append(len(hit) / n_samples)
            out[f"contact_fraction_{finger}"] = fractions[-1]
        out["min_contact_fraction"] = float(min(fractions)) if fractions else 0.0
        out["success"] = float(out["min_contact_fraction"] >= success["min_contact_fraction"])
    return out
