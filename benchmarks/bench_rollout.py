"""Simulated seconds per wall second of a full ``grasp_ball`` episode, per controller, vs zero torque.

Run: ``python benchmarks/bench_rollout.py [--task grasp_ball] [--repeats N] [--profile] [--stages]``.
The controllers run through :func:`compliant_hand.rollout.run_episode` (targets, controller,
plant step, contact readout, logging). The zero-torque baseline steps the same compiled task
for the same number of steps with ``tau = 0`` and does the contact work ``run_episode`` does
(the per-step hand-contact force readout, the full contact records every ``LOG_EVERY``
steps) and fires the scripted events, so the ratio isolates what the controller, the target
stream and the logging cost on top of the plant. ``plant_only`` replays the adaptive
episode's actuator commands through bare ``mj_step`` (and the events): the floor. Each
figure is the best of ``--repeats`` runs. ``--stages`` times the stages of one adaptive
episode (each stage's calls wrapped with a timer; the wrapper's own cost is measured and
subtracted). Last line: ``adaptive_rtf=<float> zero_torque_rtf=<float> ratio=<float>``.
"""

from __future__ import annotations

import argparse
import cProfile
import math
import pstats
import time
import warnings

import mujoco
import numpy as np

from compliant_hand import rollout
from compliant_hand.controllers.registry import make_controller
from compliant_hand.rollout import LOG_EVERY, run_episode
from compliant_hand.scenarios import make_task
from compliant_hand.sim import hand_sim
from compliant_hand.sim.contact import ContactForceLog

CONTROLLERS = ("adaptive", "fixed", "position")


def _contact_work(task):
    """The per-step contact work of run_episode, as a function of the step index."""
    readout = getattr(task, "contact_readout", None)
    if readout is None:  # a rollout that reads every contact every step
        return lambda k: task.hand_object_contacts()
    acc, out = np.zeros((2, 6)), [np.empty(64)]

    def work(k):
        if out[0].size < task.sim.data.ncon:
            out[0] = np.empty(2 * task.sim.data.ncon)
        readout.read(acc, out[0])
        if k % LOG_EVERY == 0:
            task.contact_arrays()

    return work


def zero_torque_episode(task) -> None:
    """The same episode length with zero torque; same events and contact work per step."""
    sim = task.sim
    task.reset()
    zeros = np.zeros(task.hand.nv)
    dt = sim.timestep
    work = _contact_work(task)
    for k in range(int(round(task.spec.duration / dt))):
        task.apply_events(k * dt)
        sim.step(zeros)
        work(k)


def plant_only(task, ctrls: np.ndarray) -> None:
    """Replay recorded actuator commands through bare mj_step (plus the scripted events)."""
    sim = task.sim
    task.reset()
    model, data, dt = sim.model, sim.data, sim.timestep
    for k, ctrl in enumerate(ctrls):
        task.apply_events(k * dt)
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data)


def _best_wall(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def stage_profile(task, seed: int) -> None:
    """Per-stage µs/step of one adaptive episode (each stage's calls wrapped with a timer)."""
    pc = time.perf_counter
    spent: dict[str, list] = {}
    undo = []

    def wrap(owner, name, label):
        fn = getattr(owner, name, None)
        if fn is None:
            return
        cell = spent.setdefault(label, [0.0, 0])

        def timed(*args, **kwargs):
            t0 = pc()
            try:
                return fn(*args, **kwargs)
            finally:
                cell[0] += pc() - t0
                cell[1] += 1

        own = vars(owner)
        undo.append((owner, name, name in own, own.get(name)))
        setattr(owner, name, timed)

    controller = make_controller("adaptive", task.hand)
    run_episode(task, controller, seed=seed)
    plain = math.inf
    for _ in range(3):
        t0 = pc()
        run_episode(task, controller, seed=seed)
        plain = min(plain, pc() - t0)
    sim = task.sim
    wrap(task, "apply_events", "scripted events")
    wrap(controller.hand, "update_trusted", "model update (update_trusted)")
    wrap(controller, "compute", "controller.compute")
    wrap(sim, "step", "plant step (HandSim.step)")
    wrap(hand_sim.mujoco, "mj_step", "  of which mj_step")
    wrap(ContactForceLog, "add_step", "contact forces, every step")
    wrap(task, "contact_arrays", "contact records")
    for name in ("add_contacts", "sample", "arrays", "metrics", "meta"):
        wrap(rollout.EpisodeRecorder, name, f"recorder.{name}")
    from compliant_hand.targets import scripted

    wrap(scripted.ScriptedSource, "__call__", "target source")
    probe = [0.0, 0]

    def noop():
        return None

    t0 = pc()
    for _ in range(20000):  # the wrapper's own cost per call
        t1 = pc()
        try:
            noop()
        finally:
            probe[0] += pc() - t1
            probe[1] += 1
    per_call = max(0.0, (pc() - t0) / 20000 - probe[0] / probe[1])
    try:
        t0 = pc()
        run_episode(task, controller, seed=seed)
        wrapped = pc() - t0
    finally:
        for owner, name, had, orig in reversed(undo):
            if had:
                setattr(owner, name, orig)
            else:
                delattr(owner, name)
    n = int(round(task.spec.duration / sim.timestep))
    print(
        f"\nper-stage, one adaptive episode ({n} steps; {plain / n * 1e6:.1f} us/step unwrapped, "
        f"{wrapped / n * 1e6:.1f} wrapped; wrapper cost {per_call * 1e6:.2f} us/call subtracted):"
    )
    top = 0.0
    for label, (seconds, calls) in sorted(spent.items(), key=lambda kv: -kv[1][0]):
        if calls == 0:
            continue
        own = seconds - calls * per_call
        if not label.startswith("  "):
            top += own
        print(f"  {label:<32} {own / n * 1e6:8.2f} us/step  ({calls} calls)")
    rest = wrapped - top - per_call * sum(c for _, c in spent.values())
    print(f"  {'the loop itself (the rest)':<32} {rest / n * 1e6:8.2f} us/step")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="grasp_ball")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--profile", action="store_true", help="cProfile one adaptive episode")
    parser.add_argument("--stages", action="store_true", help="per-stage times of one adaptive episode")
    args = parser.parse_args(argv)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        task = make_task(args.task)
    duration = task.spec.duration
    print(
        f"task={args.task} duration={duration:.2f}s steps={int(round(duration / task.sim.timestep))} "
        f"repeats={args.repeats}"
    )

    rtf: dict[str, float] = {}
    ctrls: list[np.ndarray] = []

    def record(k, t):
        ctrls.append(task.sim.data.ctrl.copy())

    for name in CONTROLLERS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            controller = make_controller(name, task.hand)
        run_episode(task, controller, seed=args.seed)  # warm-up (kernels loaded)
        wall = _best_wall(lambda c=controller: run_episode(task, c, seed=args.seed), args.repeats)
        rtf[name] = duration / wall
        print(f"{name:>12}: wall={wall:.3f}s rtf={rtf[name]:.2f}")
        if name == "adaptive":
            run_episode(task, controller, seed=args.seed, on_step=record)
    wall = _best_wall(lambda: zero_torque_episode(task), args.repeats)
    rtf["zero_torque"] = duration / wall
    print(f"{'zero_torque':>12}: wall={wall:.3f}s rtf={rtf['zero_torque']:.2f}")
    commands = np.array(ctrls)
    wall = _best_wall(lambda: plant_only(task, commands), args.repeats)
    print(
        f"{'plant_only':>12}: wall={wall:.3f}s rtf={duration / wall:.2f}  (bare mj_step replay of the "
        f"adaptive episode: the floor)"
    )

    if args.stages:
        stage_profile(task, args.seed)
    if args.profile:
        controller = make_controller("adaptive", task.hand)
        prof = cProfile.Profile()
        prof.runcall(run_episode, task, controller, seed=args.seed)
        pstats.Stats(prof).sort_stats("tottime").print_stats(20)

    print(
        f"adaptive_rtf={rtf['adaptive']:.3f} zero_torque_rtf={rtf['zero_torque']:.3f} "
        f"ratio={rtf['adaptive'] / rtf['zero_torque']:.3f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(argv=None))
