"""run_episode: the one loop that wires a target source, a controller and the plant together.

One control step (1 kHz, the plant's timestep)::

    task.apply_events(t)                      # scripted scene events (support removal)
    q_des = source(t)                         # None: hold the last target, fresh=False
    hooks: q_des, (q, v) altered              # faults, disturbances
    out = controller.compute(q, v, q_des, dt) # filter, gains, model term, saturation
    hooks: tau altered
    sim.step(tau)                             # MuJoCo
    recorder.add_step()                       # every step: contact normal forces (force metrics)
    every log_every steps: task.contact_arrays() (the contact records), record,
        observers.sample(...) (with Contact records), pacer.wait()

The torque checks (non-finite, out of limit, saturated steps, peak |τ|) run on chunks of
steps. The same loop serves the campaigns (no pacer: as fast as it can) and live
teleoperation (a wall-clock :class:`~compliant_hand.pacing.RateLimiter` as pacer and the
meshcat viewer as an observer), so both write the same log layout (:class:`EpisodeRecorder`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from compliant_hand.controllers import Controller
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.hooks import EpisodeHook, EpisodeObserver
from compliant_hand.recorder import LOG_EVERY, LOG_KEYS, EpisodeRecorder
from compliant_hand.results import EpisodeLog
from compliant_hand.scenarios.task import Task
from compliant_hand.targets import ScriptedSource, TargetSource

__all__ = ["LOG_EVERY", "LOG_KEYS", "EpisodeRecorder", "run_episode"]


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
    model = controller.hand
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
            if hooks:
                out = controller.compute(q_meas, v_meas, q_cmd, dt, fresh=fresh)
            else:  # the plant's own state (fresh, finite arrays, see HandSim.step): no second check
                model.update_trusted(q_meas, v_meas)
                out = controller.compute(q_meas, v_meas, q_cmd, dt, fresh=fresh, model_updated=True)
            tau = out.tau
            torques.add(tau, out.saturated)
            for hook in hooks:
                tau = hook.actuate(t, tau)
            next_state = sim.step(tau)
            steps = k + 1
            add_step()  # every step: the contacts' normal forces (force metrics)
            if k % log_every == 0:  # the full contact records at the log rate
                found = task.contact_arrays()
                sent = out._replace(tau=tau)
                recorder.sample(t, state.q, state.v, sent, found)
                if observers:
                    contacts = task.contacts_from(found)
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
