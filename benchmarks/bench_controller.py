"""Median time per compute() of the adaptive controller on the Shadow hand (24 DoF, N = 10).

Also times the bare Pinocchio work a model-aware controller cannot avoid (crba + gravity)
in the same run, and a loop that updates the model itself and hands it over with
``compute(..., model_updated=True)`` against one that lets ``compute`` update it again.
Last line: ``controller_us=... bare_pinocchio_us=... ratio=...`` for ``tau_model="gravity"``.

Usage: python benchmarks/bench_controller.py [--calls 10000]
"""

import argparse
import time

import numpy as np
import pinocchio as pin

from compliant_hand import HandModel
from compliant_hand.controllers import TAU_MODELS, AdaptiveImpedanceController


def median_us(fn, calls: int, batch: int = 50) -> float:
    """Median over batches of ``batch`` calls, in µs per call (timer overhead amortised)."""
    samples = []
    for _ in range(max(1, calls // batch)):
        t0 = time.perf_counter()
        for _ in range(batch):
            fn()
        samples.append((time.perf_counter() - t0) / batch)
    return float(np.median(samples) * 1e6)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--calls", type=int, default=10000)
    args = parser.parse_args()
    hand = HandModel.shadow_hand()
    rng = np.random.default_rng(0)
    qs = [hand.random_configuration(rng) for _ in range(64)]
    vs = [0.1 * rng.normal(size=hand.nv) for _ in range(64)]
    q_des = hand.random_configuration(rng)
    dt = 0.001
    results = {}
    for tau_model in TAU_MODELS:
        ctrl = AdaptiveImpedanceController(hand, tau_model=tau_model, n_basis=10)
        ctrl.reset(qs[0])
        i = [0]

        def step(ctrl=ctrl, i=i):
            k = i[0] = (i[0] + 1) & 63
            ctrl.compute(qs[k], vs[k], q_des, dt)

        for _ in range(500):
            step()
        results[tau_model] = median_us(step, args.calls)
        print(f"tau_model={tau_model:<20} {results[tau_model]:8.2f} us/compute")
    ctrl = AdaptiveImpedanceController(hand, tau_model="gravity", n_basis=10)
    for flag in (False, True):
        ctrl.reset(qs[0])
        i = [0]

        def loop(ctrl=ctrl, i=i, flag=flag):  # the caller needs the model too (e.g. fingertips)
            k = i[0] = (i[0] + 1) & 63
            hand.update(qs[k], vs[k])
            ctrl.compute(qs[k], vs[k], q_des, dt, model_updated=flag)

        for _ in range(500):
            loop()
        us = median_us(loop, args.calls)
        print(f"caller updates the model, model_updated={flag!s:<5} {us:8.2f} us/step")
    model, data = hand.model, hand.data
    j = [0]

    def bare():
        k = j[0] = (j[0] + 1) & 63
        pin.crba(model, data, qs[k])
        pin.computeGeneralizedGravity(model, data, qs[k])

    for _ in range(500):
        bare()
    bare_us = median_us(bare, args.calls)
    print(f"bare pinocchio crba+gravity {bare_us:8.2f} us")
    c = results["gravity"]
    print(f"controller_us={c:.2f} bare_pinocchio_us={bare_us:.2f} ratio={c / bare_us:.2f}")


if __name__ == "__main__":
    main()
