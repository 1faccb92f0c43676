"""Median time per compute() of the adaptive controller on the Shadow hand (24 DoF, N = 10).

Also times the bare Pinocchio work a model-aware controller cannot avoid (crba + gravity)
in the same run, and a loop that updates the model itself and hands it over with
``compute(..., model_updated=True)`` against one that lets ``compute`` update it again.
The compiled kernels (numba, the ``fast`` extra) and the numpy reference path are timed in
the same run (interleaved rounds), with a per-stage table of each: validation, target
filter (with e, ε and J_e), model update, law (watchdog, τ_model, adaptation, gains),
saturation. The first call's kernel compile/load time is reported, not counted.
Last line: ``controller_us=... bare_pinocchio_us=... ratio=...`` for ``tau_model="gravity"``
on the default path (kernels when numba is installed). The table's sum adds the stages
compute() runs on each path (kernels: validation, model update, the fused call).

Usage: python benchmarks/bench_controller.py [--calls 10000] [--rounds 5] [--compile-time]
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
import warnings

import numpy as np
import pinocchio as pin

from compliant_hand import HandModel
from compliant_hand.controllers import TAU_MODELS, AdaptiveImpedanceController
from compliant_hand.controllers.layout import OUT_ROWS
from compliant_hand.hand_model.jit import ENV, kernels_enabled
from compliant_hand.hand_model.validation import check_state

DT = 0.001


def median_us(fn, calls: int, batch: int = 50) -> float:
    """Median over batches of ``batch`` calls, in µs per call (timer overhead amortised)."""
    samples = []
    for _ in range(max(1, calls // batch)):
        t0 = time.perf_counter()
        for _ in range(batch):
            fn()
        samples.append((time.perf_counter() - t0) / batch)
    return float(np.median(samples) * 1e6)


def build(hand, mode: str, **kw) -> AdaptiveImpedanceController:
    """An adaptive controller on the ``mode`` path (``numpy`` or ``auto``)."""
    old = os.environ.get(ENV)
    os.environ[ENV] = mode
    try:
        return AdaptiveImpedanceController(hand, n_basis=10, **kw)
    finally:
        if old is None:
            os.environ.pop(ENV)
        else:
            os.environ[ENV] = old


class Inputs:
    """64 in-limit states cycled through (the same for every variant)."""

    def __init__(self, hand: HandModel):
        rng = np.random.default_rng(0)
        self.qs = [hand.random_configuration(rng) for _ in range(64)]
        self.vs = [0.1 * rng.normal(size=hand.nv) for _ in range(64)]
        self.q_des = hand.random_configuration(rng)
        self.k = 0

    def next(self) -> tuple[np.ndarray, np.ndarray]:
        self.k = (self.k + 1) & 63
        return self.qs[self.k], self.vs[self.k]


def stage_fns(ctrl: AdaptiveImpedanceController, x: Inputs) -> dict:
    """The stages of compute() as it calls them, each on its own (the state they mutate is scratch)."""
    hand, flt, nv = ctrl.hand, ctrl.target_filter, ctrl.nv
    kern = ctrl._kernels
    q, v = x.qs[0], x.vs[0]
    hand.update(q, v)
    M = hand.mass_matrix(copy=False)
    qh, vh = hand.q, hand.v
    out, sat = np.empty((OUT_ROWS, nv)), np.empty(nv, dtype=bool)
    e, eps = qh - flt.filter(x.q_des, DT), vh + ctrl.pi * (qh - x.q_des)
    tau_m = hand.gravity()

    finite = hand._all_finite  # what HandModel.update checks before Pinocchio runs (its fast path)

    def validation():
        qc, vc = np.frombuffer(q.tobytes()), np.frombuffer(v.tobytes())  # its read-only copies
        if not (finite(qc, vc) if finite is not None else math.isfinite(np.vdot(qc, vc))):
            check_state(qc, vc, nv)
        if not (type(x.q_des) is np.ndarray and x.q_des.dtype == np.float64 and x.q_des.shape == (nv,)):
            flt._numeric(x.q_des, "q_des")

    def model_update():
        hand.update_trusted(qh, vh)
        hand.mass_matrix(copy=False)

    if kern is not None:

        def target_filter():
            kern.control_errors(x.q_des, DT, -1, flt._buf, flt._fs, flt._st, qh, vh, ctrl.pi, M, out)

        def law():  # the law kernel also forms and saturates τ
            ctrl.watchdog.check(qh, DT, ctrl._last_tau)
            ctrl.model_term(hand, M, e, vh, None, None, ctrl.pi)
            ctrl._fast(tau_m, e, vh, eps, DT, M, out, sat)

        def saturation():  # the torque law alone (constant gains, watchdog idle)
            kern.constant_law(tau_m, gains, e, vh, ctrl._wd_idle[0], False, ctrl._cbuf, ctrl._cst, out, sat)

        def fused():
            ctrl._fused(x.q_des, DT, -1, qh, vh, M)

        gains = np.stack(ctrl.gains())

    else:

        def target_filter():
            target = np.empty(nv)
            flt._filter_numpy(x.q_des, DT, None, target)
            err = qh - target
            ep = vh + ctrl.pi * err
            0.5 * float(ep @ M @ ep)

        def law():
            ctrl.watchdog.check(qh, DT, ctrl._last_tau)
            ctrl.model_term(hand, M, e, vh, None, None, ctrl.pi)
            ctrl.advance(e, vh, eps, DT, M)
            ctrl.gains()

        def saturation():
            K, D, ff = ctrl.gains()
            ctrl._torque_numpy(qh, tau_m, K, D, ff, e, vh)

    stages = {
        "validation (q, v, q_des)": validation,
        "model update (crba, gravity, M view)": model_update,
        "target filter (+ e, eps, J_e)": target_filter,
        "law (watchdog, tau_model, adaptation, gains)": law,
        "saturation (tau, clip, counts)": saturation,
    }
    if kern is not None:
        stages["[fused: filter ... saturation, one call]"] = fused
    return stages


def runs(names, mode: str) -> list[str]:
    """The stages compute() runs on ``mode``'s path with tau_model="gravity" (the sum's rows)."""
    if mode == "numpy":
        return [s for s in names if not s.startswith("[")]
    return [s for s in names if s.startswith(("validation", "model update", "[fused"))]


def compile_time() -> None:
    """First-call time of the kernels in fresh processes: a cold numba cache, then a warm one."""
    import tempfile

    code = (
        "import time, warnings; warnings.simplefilter('ignore'); import numpy as np\n"
        "from compliant_hand import HandModel\n"
        "from compliant_hand.controllers import AdaptiveImpedanceController as A\n"
        "h = HandModel.shadow_hand(); c = A(h); c.reset(h.neutral()); t = time.perf_counter()\n"
        "c.compute(h.neutral(), np.zeros(h.nv), h.neutral(), 0.001); print(time.perf_counter() - t)\n"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("cold cache (compile)", "warm cache (load)"):
            run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
            print(f"first compute(), {label}: {float(run.stdout.split()[-1]):.2f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=10000)
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds (median of each pooled)")
    parser.add_argument(
        "--compile-time", action="store_true", help="time the kernels' first call (cold/warm)"
    )
    args = parser.parse_args()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hand = HandModel.shadow_hand()
    x = Inputs(hand)
    modes = ["auto", "numpy"] if kernels_enabled() else ["numpy"]
    label = {"auto": "kernels", "numpy": "numpy"}
    variants, first = {}, {}
    for mode in modes:
        for tau_model in TAU_MODELS:
            ctrl = build(hand, mode, tau_model=tau_model)
            ctrl.reset(x.qs[0])

            def step(ctrl=ctrl):
                q, v = x.next()
                ctrl.compute(q, v, x.q_des, DT)

            t0 = time.perf_counter()
            step()
            first[mode, tau_model] = time.perf_counter() - t0
            variants[mode, tau_model] = step
        for flag in (False, True):
            ctrl = build(hand, mode)
            ctrl.reset(x.qs[0])

            def loop(ctrl=ctrl, flag=flag):  # the caller needs the model too (e.g. fingertips)
                q, v = x.next()
                hand.update(q, v)
                ctrl.compute(q, v, x.q_des, DT, model_updated=flag)

            variants[mode, f"model_updated={flag}"] = loop
    model, data = hand.model, hand.data

    def bare():
        q, _ = x.next()
        pin.crba(model, data, q)
        pin.computeGeneralizedGravity(model, data, q)

    variants["bare", "crba+gravity"] = bare
    stages = {mode: stage_fns(build(hand, mode), x) for mode in modes}
    for fn in variants.values():
        for _ in range(500):
            fn()
    samples: dict = {key: [] for key in variants}
    stage_samples: dict = {(m, s): [] for m in modes for s in stages[m]}
    per_round = max(args.calls // args.rounds, 500)
    for _ in range(args.rounds):
        for key, fn in variants.items():
            samples[key].append(median_us(fn, per_round))
        for m in modes:
            for s, fn in stages[m].items():
                stage_samples[m, s].append(median_us(fn, per_round // 2))
    us = {key: float(np.median(v)) for key, v in samples.items()}
    bare_us = us["bare", "crba+gravity"]
    print(f"hand={hand.name} nv={hand.nv} N=10, {args.rounds} rounds x {per_round} calls")
    print(f"pinocchio {pin.__version__}, numpy {np.__version__}")
    for mode in modes:
        print(f"-- {label[mode]} path (first compute: {first[mode, 'gravity'] * 1e3:.1f} ms, not counted)")
        for tau_model in TAU_MODELS:
            print(
                f"tau_model={tau_model:<20} {us[mode, tau_model]:8.2f} us/compute  "
                f"ratio={us[mode, tau_model] / bare_us:5.2f}"
            )
        for flag in (False, True):
            step_us = us[mode, f"model_updated={flag}"]
            print(f"caller updates the model, model_updated={flag!s:<5} {step_us:8.2f} us/step")
    print(f"bare pinocchio crba+gravity     {bare_us:8.2f} us")
    print("\nper-stage (each stage on its own, us/call; tau_model=gravity):")
    print(f"  {'stage':<46}" + "".join(f"{label[m]:>10}" for m in modes))
    for s in stages[modes[0]]:
        print(
            f"  {s:<46}"
            + "".join(
                f"{np.median(stage_samples[m, s]):10.2f}" if (m, s) in stage_samples else f"{'':10}"
                for m in modes
            )
        )
    total = {m: sum(np.median(stage_samples[m, s]) for s in runs(stages[m], m)) for m in modes}
    print(f"  {'sum of the stages compute() runs':<46}" + "".join(f"{total[m]:10.2f}" for m in modes))
    print(f"  {'compute() (measured)':<46}" + "".join(f"{us[m, 'gravity']:10.2f}" for m in modes))
    if "auto" in modes:
        print("  (kernels: compute() runs validation, model update and the fused call, which does the")
        print("   filter ... saturation and the phase basis; the filter, law and saturation rows are")
        print("   the separate kernels of a Python model term's path: the law row includes the torque")
        print("   and saturation, the saturation row is the torque kernel alone)")
    if args.compile_time and "auto" in modes:
        compile_time()
    for mode in modes[1:]:
        print(
            f"{label[mode]} reference path: controller_us={us[mode, 'gravity']:.2f} "
            f"ratio={us[mode, 'gravity'] / bare_us:.2f}"
        )
    c = us[modes[0], "gravity"]
    print(f"controller_us={c:.2f} bare_pinocchio_us={bare_us:.2f} ratio={c / bare_us:.2f}")


if __name__ == "__main__":
    main()
