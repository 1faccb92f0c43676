"""Soak: hours of simulated teleoperation with the adaptive controller, looking for wind-up.

The hand (palm down over the fixed mouse of ``touch_mouse``, so fingers hit an object on
most targets) follows random reachable targets that change every 0.5–2 s: a key pose of
the task's demonstrator plus a uniform offset of ±0.3 rad on the fingers the task moves,
or (half of the time) a uniform random flexion within the joint limits; the stream comes
at 30 Hz with 5 mrad noise, like a camera. The controller runs at 1 kHz with the
shipped ``default`` preset and with ``seed_exact``.

Per window (10 simulated minutes by default) it reports max |θ| (every adaptive weight),
max K_s, max |q̇|, the count of non-finite torques / refused steps, hand-object contact
fraction, and the mean and max kinetic energy ½ q̇ᵀ M q̇; the energy check compares the last
window's mean kinetic energy with the first's (growth = ratio > 2).

    .venv/bin/python benchmarks/soak.py --sim-hours 1          # the issue's soak (~20-40 min wall per preset)
    .venv/bin/python benchmarks/soak.py --sim-hours 0.05 --window-minutes 1   # a quick look

Writes ``out/soak/soak.json`` and ``out/soak/soak.png``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from compliant_hand.controllers.registry import make_controller
from compliant_hand.exceptions import CompliantHandError
from compliant_hand.io import atomic_write_bytes, atomic_write_json
from compliant_hand.scenarios import make_task

FRAME_HZ = 30.0
NOISE = 0.005  # [rad]
OFFSET = 0.3  # [rad]
ENERGY_GROWTH_LIMIT = 2.0


class RandomTargets:
    """Random reachable targets, held 0.5-2 s, streamed at 30 Hz with noise."""

    def __init__(self, task, seed: int):
        self.rng = np.random.default_rng(seed)
        hand = task.hand
        self.lo, self.hi = hand.lower, hand.upper
        self.mask = task.perturbed_joints
        self.poses = np.asarray(task.reference.poses)
        self.q0 = task.q0
        self.goal = self.q0.copy()
        self.switch_at = 0.0
        self.frame = -1
        self.current = self.q0.copy()
        self.switches = 0

    def _new_goal(self) -> np.ndarray:
        rng = self.rng
        if rng.random() < 0.5:
            q = self.poses[rng.integers(len(self.poses))].copy()
            q[self.mask] += rng.uniform(-OFFSET, OFFSET, int(self.mask.sum()))
        else:
            q = self.q0.copy()
            q[self.mask] = rng.uniform(self.lo[self.mask], self.hi[self.mask])
        return np.clip(q, self.lo, self.hi)

    def __call__(self, t: float) -> np.ndarray:
        if t >= self.switch_at:
            self.goal = self._new_goal()
            self.switch_at = t + float(self.rng.uniform(0.5, 2.0))
            self.switches += 1
        frame = int(math.floor(t * FRAME_HZ + 1e-9))
        if frame != self.frame:
            self.frame = frame
            noise = self.rng.normal(0.0, NOISE, self.goal.size) * self.mask
            self.current = np.clip(self.goal + noise, self.lo, self.hi)
        return self.current


def _new_window() -> dict:
    return {
        "max_abs_theta": 0.0,
        "max_stiffness": 0.0,
        "max_abs_qdot": 0.0,
        "max_abs_ff": 0.0,
        "nonfinite": 0,
        "refused": 0,
        "ke_sum": 0.0,
        "ke_n": 0,
        "ke_max": 0.0,
        "max_stiffness_over_bound": 0.0,
        "contact_samples": 0,
        "samples": 0,
        "saturated_steps": 0,
    }


def soak(preset: str, sim_seconds: float, window_s: float, task_name: str, seed: int) -> dict:
    """Run one preset for ``sim_seconds``; return per-window statistics."""
    task = make_task(task_name)
    sim, hand = task.sim, task.hand
    ctrl = make_controller("adaptive", hand, preset=preset)
    task.reset()
    ctrl.reset(task.q0)
    targets = RandomTargets(task, seed)
    dt = sim.timestep
    n_steps = int(round(sim_seconds / dt))
    per_window = int(round(window_s / dt))
    windows, w = [], _new_window()
    errors: list[str] = []
    k_bound = ctrl.k_max  # the default bound (enforced only when ctrl.bounds is on)
    t0 = time.perf_counter()
    for k in range(n_steps):
        t = k * dt
        state = sim.state()
        q_des = targets(t)
        try:
            out = ctrl.compute(state.q, state.v, q_des, dt)
            if not np.isfinite(out.tau).all():
                w["nonfinite"] += 1
                raise CompliantHandError("non-finite torque")
            w["saturated_steps"] += int(out.saturated.any())
            sim.step(out.tau)
        except CompliantHandError as exc:  # refused or diverged: count, restart the hand, go on
            w["refused"] += 1
            if len(errors) < 20:
                errors.append(f"t={t:.3f}s: {type(exc).__name__}: {str(exc)[:200]}")
            task.reset()
            ctrl.reset(task.q0)
            continue
        if k % 10 == 0:
            v = state.v
            w["max_abs_qdot"] = max(w["max_abs_qdot"], float(np.max(np.abs(v))))
            w["max_abs_ff"] = max(w["max_abs_ff"], float(np.max(np.abs(out.feedforward))))
            w["max_stiffness"] = max(w["max_stiffness"], float(np.max(out.stiffness)))
            w["max_stiffness_over_bound"] = max(
                w["max_stiffness_over_bound"], float(np.max(out.stiffness / k_bound))
            )
            M = ctrl.hand.mass_matrix(copy=False)  # updated at (q, v) by compute
            ke = 0.5 * float(v @ M @ v)
            w["ke_sum"] += ke
            w["ke_n"] += 1
            w["ke_max"] = max(w["ke_max"], ke)
        if k % 200 == 0:
            w["max_abs_theta"] = max(w["max_abs_theta"], float(np.max(np.abs(ctrl.theta))))
            w["samples"] += 1
            w["contact_samples"] += int(bool(task.hand_object_contacts()))
        if (k + 1) % per_window == 0 or k == n_steps - 1:
            w["t_end_min"] = (k + 1) * dt / 60.0
            w["ke_mean"] = w.pop("ke_sum") / max(w.pop("ke_n"), 1)
            w["contact_fraction"] = w.pop("contact_samples") / max(w.pop("samples"), 1)
            windows.append(w)
            w = _new_window()
    wall = time.perf_counter() - t0
    ke = [x["ke_mean"] for x in windows]
    growth = ke[-1] / ke[0] if len(ke) > 1 and ke[0] > 0 else None
    return {
        "preset": preset,
        "bounds_enforced": bool(ctrl.bounds),
        "k_max_max": float(np.max(k_bound)),
        "sim_seconds": n_steps * dt,
        "wall_seconds": wall,
        "wall_seconds_per_sim_hour": wall / (n_steps * dt) * 3600.0,
        "target_switches": targets.switches,
        "windows": windows,
        "nan_count": int(sum(x["nonfinite"] for x in windows)),
        "refused_steps": int(sum(x["refused"] for x in windows)),
        "errors": errors,
        "max_abs_theta": max(x["max_abs_theta"] for x in windows),
        "max_stiffness": max(x["max_stiffness"] for x in windows),
        "max_abs_ff": max(x["max_abs_ff"] for x in windows),
        "max_abs_qdot": max(x["max_abs_qdot"] for x in windows),
        "energy_ratio_last_first": growth,
        "energy_growth": bool(growth is not None and growth > ENERGY_GROWTH_LIMIT),
    }


def _figure(results: list[dict], path: Path) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no figure", file=sys.stderr)
        return
    import io

    keys = [
        ("max_abs_theta", "max |θ|"),
        ("max_stiffness", "max K_s [N m/rad]"),
        ("max_abs_ff", "max |v| (feedforward) [N m]"),
        ("ke_mean", "mean kinetic energy [J]"),
    ]
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.4))
    for ax, (key, label) in zip(axes, keys, strict=True):
        for r in results:
            t = [w["t_end_min"] for w in r["windows"]]
            ax.plot(t, [w[key] for w in r["windows"]], marker="o", label=r["preset"])
        ax.set_xlabel("simulated time [min]")
        ax.set_title(label)
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sim-hours", type=float, default=1.0)
    p.add_argument("--window-minutes", type=float, default=10.0)
    p.add_argument("--presets", default="default,seed_exact")
    p.add_argument("--task", default="touch_mouse")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="out/soak")
    args = p.parse_args(argv)
    sim_s = args.sim_hours * 3600.0
    window = min(args.window_minutes * 60.0, sim_s)
    results = []
    for preset in [x.strip() for x in args.presets.split(",") if x.strip()]:
        r = soak(preset, sim_s, window, args.task, args.seed)
        results.append(r)
        print(
            f"[{preset}] {r['sim_seconds'] / 60:.1f} sim-min in {r['wall_seconds']:.0f} s wall "
            f"({r['wall_seconds_per_sim_hour'] / 60:.1f} wall-min per sim-hour); NaN {r['nan_count']}, "
            f"refused {r['refused_steps']}, energy ratio last/first {r['energy_ratio_last_first']}"
        )
        print(
            f"  {'t [min]':>8} {'max|θ|':>10} {'max K_s':>10} {'K_s/bound':>9} {'max|v|':>8} {'max|q̇|':>8} "
            f"{'KE mean':>10} {'KE max':>10} {'contact':>7} {'NaN':>4} {'refused':>7}"
        )
        for w in r["windows"]:
            ratio = f"{w['max_stiffness_over_bound']:.2f}"
            print(
                f"  {w['t_end_min']:>8.2f} {w['max_abs_theta']:>10.3g} {w['max_stiffness']:>10.3g} "
                f"{ratio:>9} {w['max_abs_ff']:>8.3g} {w['max_abs_qdot']:>8.3g} {w['ke_mean']:>10.3g} "
                f"{w['ke_max']:>10.3g} "
                f"{w['contact_fraction']:>7.0%} {w['nonfinite']:>4} {w['refused']:>7}"
            )
    out = Path(args.out)
    meta = {
        "task": args.task,
        "seed": args.seed,
        "sim_hours": args.sim_hours,
        "window_minutes": window / 60.0,
        "frame_hz": FRAME_HZ,
        "noise_rad": NOISE,
        "offset_rad": OFFSET,
        "energy_growth_limit": ENERGY_GROWTH_LIMIT,
    }
    atomic_write_json(out / "soak.json", {"config": meta, "results": results})
    _figure(results, out / "soak.png")
    print(f"wrote {out / 'soak.json'} and {out / 'soak.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
