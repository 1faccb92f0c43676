"""HandTaskEnv: one registered task as a Gymnasium environment, a compliant controller inside.

The agent acts at ``action_hz``; between two actions the chosen controller turns the
latest action into torques at the plant's 1 kHz, exactly as the campaigns' episode loop
does (:func:`~compliant_hand.rollout.run_episode`: events, controller, MuJoCo step,
contacts, a logged sample every 10 control steps), so the task metrics and ``success``
are the campaigns' own.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from compliant_hand.controllers.registry import CONTROLLERS, controller_config, from_config
from compliant_hand.envs.progress import FINGERS, finger_forces, progress
from compliant_hand.exceptions import InvalidParameterError, InvalidStateError
from compliant_hand.rollout import LOG_EVERY, EpisodeRecorder

#: The action modes: joint targets, or targets plus per-joint stiffness/damping scaling.
ACTION_MODES = ("joints", "impedance")
#: Range of the impedance mode's gain exponents: a gain is scaled by 2**a, a in [-2, 2].
IMPEDANCE_LOG2_RANGE = (-2.0, 2.0)


class _Source:
    """What the episode metadata records as the target source: the agent."""

    name = "gymnasium"

    def params(self) -> dict:
        return {"name": self.name}


class HandTaskEnv(gym.Env):
    """A task scenario (``compliant_hand.scenarios``) as a Gymnasium environment.

    Args:
        task: a registered task name (``grasp_ball``, ..., see
            :data:`~compliant_hand.scenarios.ALL_TASKS`) or a scenario YAML file.
        controller: ``"adaptive"`` (default), ``"fixed"`` or ``"position"``, built with the
            campaigns' config ``tasks/controllers/NAME.yaml`` updated by ``controller_params``.
        action: ``"joints"`` (default) or ``"impedance"`` (see below).
        action_hz: actions per second; must divide the plant rate (1000 Hz): 50 gives 20
            control steps per :meth:`step`.
        coupling: plant actuation, ``"none"`` or ``"j0"``.
        controller_params: overrides of the controller config.
        render_mode: only ``None`` (use the meshcat viewer or replay for pictures).

    **Action** (a ``float64`` Box): with ``action="joints"`` the joint targets [rad], shape
    (nv,), bounded by the joint limits (Pinocchio joint order, ``joint_names``). With
    ``action="impedance"`` shape (3 nv,): the targets, then per joint the exponents
    ``a_k, a_d`` in [-2, 2] scaling the stiffness K_s by ``2**a_k`` and the damping K_d by
    ``2**a_d`` (robosuite's variable impedance): the controller computes its own gains (the
    adaptive one keeps adapting) and its model term, and the torque is rebuilt from the
    scaled gains, ``τ = τ_model − v − 2^a_k K_s e − 2^a_d K_d ė``, saturated at the same
    effort limits. Actions outside the box are clipped; a wrong shape or a non-finite
    entry raises :class:`~compliant_hand.exceptions.InvalidStateError`.

    **Observation** (a Dict space, ``float64``): ``q`` (nv,) [rad] and ``v`` (nv,) [rad/s]
    of the hand; ``object_pose`` (n_obj, 7): position [m] and quaternion (w, x, y, z) of
    each scenario object; ``contact_force`` (5,): the normal force on each fingertip link
    (TH, FF, MF, RF, LF) summed over its contacts [N]. Flatten it with
    ``gymnasium.wrappers.FlattenObservation`` for a flat Box.

    **Reward**: the increase of the task's progress metric over the step (hold: hold time
    [s]; door, cap: the opening angle [rad]; touch: the worst finger's contact fraction;
    see :mod:`compliant_hand.envs.progress`), so an episode's return is its final metric.

    **Episode end**: truncated at the scenario's duration; terminated early only when the
    success is decided, i.e. a door or cap task has reached its angle (a hold or touch
    success depends on the whole episode).

    **info**: ``t`` [s]; ``stiffness`` K_s, ``damping`` K_d, ``feedforward`` v and
    ``tau`` τ (nv,) of the last control step; ``success`` (bool) and ``task_metric`` (the
    progress metric's value) of the episode so far; at the end also ``episode_metrics``,
    every metric a campaign writes (tracking, forces, the task's own).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        task: str = "grasp_ball",
        *,
        controller: str = "adaptive",
        action: str = "joints",
        action_hz: float = 50.0,
        coupling: str = "none",
        controller_params: dict[str, Any] | None = None,
        render_mode: str | None = None,
    ):
        from compliant_hand.scenarios import make_task

        if controller not in CONTROLLERS:
            raise InvalidParameterError(f"unknown controller {controller!r}; valid: {', '.join(CONTROLLERS)}")
        if action not in ACTION_MODES:
            raise InvalidParameterError(f"unknown action mode {action!r}; valid: {', '.join(ACTION_MODES)}")
        if render_mode is not None:
            raise InvalidParameterError(
                f"render_mode must be None (no renderer in the env), got {render_mode!r}"
            )
        self.render_mode = None
        self.task = make_task(task, coupling=coupling)
        sim, hand = self.task.sim, self.task.hand
        self.dt = float(sim.timestep)
        rate = 1.0 / self.dt
        if not (isinstance(action_hz, (int, float)) and 0 < action_hz <= rate):
            raise InvalidParameterError(f"action_hz must be in (0, {rate:g}] Hz, got {action_hz!r}")
        per = rate / float(action_hz)
        if abs(per - round(per)) > 1e-9:
            raise InvalidParameterError(
                f"action_hz={action_hz:g} must divide the plant rate {rate:g} Hz (e.g. 10, 20, 25, 50, 100)"
            )
        self.action_hz = float(action_hz)
        self.control_steps = int(round(per))
        self.n_steps = int(round(self.task.spec.duration / self.dt))  # control steps per episode
        self.controller_name = controller
        params = dict(controller_config(controller))
        params.update(controller_params or {})
        self.controller = from_config(controller, hand, params)
        self.action_mode = action
        self.joint_names = list(hand.joint_names)
        nv = self.nv = hand.nv
        lo, hi = np.asarray(hand.lower, float), np.asarray(hand.upper, float)
        if action == "impedance":
            a_lo, a_hi = IMPEDANCE_LOG2_RANGE
            lo = np.concatenate([lo, np.full(2 * nv, a_lo)])
            hi = np.concatenate([hi, np.full(2 * nv, a_hi)])
        self.action_space: spaces.Box = spaces.Box(lo, hi, dtype=np.float64)
        n_obj = len(self.task.spec.objects)
        inf = np.inf
        self.observation_space = spaces.Dict(
            {
                "q": spaces.Box(-inf, inf, (nv,), np.float64),
                "v": spaces.Box(-inf, inf, (nv,), np.float64),
                "object_pose": spaces.Box(-inf, inf, (n_obj, 7), np.float64),
                "contact_force": spaces.Box(0.0, inf, (len(FINGERS),), np.float64),
            }
        )
        self.success_spec = dict(self.task.spec.success)
        self.kind = self.success_spec["kind"]
        self._effort = np.asarray(self.controller.effort_limit, float)
        self._recorder: EpisodeRecorder | None = None
        self._k = 0
        self._seed = 0
        self._state: Any = None
        self._progress = 0.0

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Restart the scenario: scene and hand at rest at ``q0``, controller reset, target ``q0``."""
        super().reset(seed=seed)
        self._seed = 0 if seed is None else int(seed)
        self.task.reset()
        self.controller.reset(self.task.q0)
        self._recorder = EpisodeRecorder(self.task)
        self._k = 0
        self._progress = 0.0
        self._samples = 0
        self._prog = {"progress": 0.0, "success": False}
        self._target = self.task.q0.copy()
        self._scale = (np.ones(self.nv), np.ones(self.nv))
        self._state = self.task.sim.state()
        self._contacts = self.task.hand_object_contacts()
        return self._observation(), {"t": 0.0}

    def step(self, action):
        """Hold ``action`` for ``control_steps`` control steps; return the Gymnasium 5-tuple."""
        if self._recorder is None:
            raise InvalidStateError("call reset() before step()")
        self._set_action(action)
        task, sim, ctrl, rec = self.task, self.task.sim, self.controller, self._recorder
        dt, out, tau = self.dt, None, None
        end = min(self._k + self.control_steps, self.n_steps)
        while self._k < end:
            k = self._k
            t = k * dt
            task.apply_events(t)
            state = self._state
            out = ctrl.compute(state.q, state.v, self._target, dt)
            out, tau = self._torque(state, out)
            next_state = sim.step(tau)
            contacts = task.hand_object_contacts()
            rec.add_contacts(contacts)
            if k % LOG_EVERY == 0:
                rec.sample(t, state.q, state.v, out, contacts)
            self._state, self._contacts = next_state, contacts
            self._k = k + 1
        truncated = self._k >= self.n_steps
        samples = len(rec.logs["t"])
        if samples != self._samples:  # the metrics change only with a new logged sample
            self._samples = samples
            self._prog = progress(self.success_spec, rec.arrays(), self._meta())
        prog = self._prog
        reward = prog["progress"] - self._progress
        self._progress = prog["progress"]
        terminated = bool(prog["success"] and self.kind in ("door", "cap") and not truncated)
        info: dict[str, Any] = {
            "t": self._k * dt,
            "success": prog["success"],
            "task_metric": prog["progress"],
        }
        if out is not None:
            info.update(
                stiffness=np.array(out.stiffness, float),
                damping=np.array(out.damping, float),
                feedforward=np.array(out.feedforward, float),
                tau=np.array(tau, float),
            )
        if terminated or truncated:
            m = rec.metrics(rec.arrays(), self._meta())
            info["episode_metrics"] = {k: float(v) for k, v in m.items()}
        return self._observation(), float(reward), terminated, bool(truncated), info

    # ------------------------------------------------------------------ helpers
    def _meta(self) -> dict:
        assert self._recorder is not None
        return self._recorder.meta(self.controller, self._seed, _Source(), (), LOG_EVERY)

    @property
    def task_metric_name(self) -> str:
        """The task metric the reward is the progress of (``hold_time``, ...)."""
        from compliant_hand.envs.progress import progress_metric

        return progress_metric(self.kind)

    def _set_action(self, action) -> None:
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidStateError(
                f"action must be numbers of shape {self.action_space.shape}, got {type(action).__name__}"
            ) from None
        if a.shape != self.action_space.shape:
            raise InvalidStateError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            names = [self._action_name(i) for i in bad[:5]]
            raise InvalidStateError(f"action has non-finite entries at {names} ({a[bad[:5]].tolist()})")
        a = np.clip(a, self.action_space.low, self.action_space.high)
        nv = self.nv
        self._target = a[:nv].copy()
        if self.action_mode == "impedance":
            self._scale = (np.exp2(a[nv : 2 * nv]), np.exp2(a[2 * nv :]))

    def _action_name(self, i: int) -> str:
        nv = self.nv
        if i < nv:
            return self.joint_names[i]
        return f"{'stiffness' if i < 2 * nv else 'damping'}_{self.joint_names[i % nv]}"

    def _torque(self, state, out):
        """The controller's torque, or the one rebuilt from scaled gains (impedance mode)."""
        if self.action_mode == "joints":
            return out, out.tau
        sk, sd = self._scale
        K, D = out.stiffness * sk, out.damping * sd
        e = state.q - out.q_des
        raw = out.tau_model - out.feedforward
        raw = raw - K * e
        raw = raw - D * state.v
        tau = np.clip(raw, -self._effort, self._effort)
        out = out._replace(tau=tau, stiffness=K, damping=D, saturated=tau != raw, tau_unsaturated=raw)
        return out, tau

    def _observation(self) -> dict[str, np.ndarray]:
        state = self._state
        return {
            "q": np.array(state.q, dtype=np.float64),
            "v": np.array(state.v, dtype=np.float64),
            "object_pose": np.array(self.task.object_poses(), dtype=np.float64),
            "contact_force": finger_forces(self._contacts, self.task.finger_bodies),
        }
