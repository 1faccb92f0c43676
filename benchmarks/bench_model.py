"""Cost of one HandModel.update + mass_matrix + gravity vs the bare Pinocchio calls.

Run: ``python benchmarks/bench_model.py [--calls N] [--hand shadow|allegro]``. Both loops
see the same precomputed random in-limit states, run interleaved in batches (so machine
noise hits both alike), and report the median per-call time over the batches. The last
line is ``model_update_us=<float> bare_pinocchio_us=<float> ratio=<float>``.

With ``--breakdown`` it also times the pieces of the wrapped path (input validation,
CRBA, gravity, symmetrising and copying M) to show where the overhead goes, and the two
ways of forming ``M a + C(q, v) w`` (the Coriolis matrix and two products, as
``tau_model="reference_dynamics"`` did; :meth:`HandModel.inertial_torque`'s two RNEA passes).

Where the wrapped path's time goes beyond the two Pinocchio calls: two read-only copies
of q and v (``np.frombuffer`` of their bytes), one finiteness test (``q·v``), and three
Python method calls; M and g are not copied again (``mass_matrix()``/``gravity()``
hand out the copies ``pin.crba``/``pin.computeGeneralizedGravity`` return anyway, which
the bare loop throws away).
"""

from __future__ import annotations

import argparse
import math
import time
import warnings

import numpy as np
import pinocchio as pin

from compliant_hand.hand_model import HandModel, check_vector

BATCH = 100


def _median_us(fn, states: list[tuple[np.ndarray, np.ndarray]]) -> float:
    per_call = []
    for start in range(0, len(states), BATCH):
        chunk = states[start : start + BATCH]
        t0 = time.perf_counter_ns()
        for q, v in chunk:
            fn(q, v)
        per_call.append((time.perf_counter_ns() - t0) / len(chunk) / 1e3)
    return float(np.median(per_call))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20_000, help="calls per variant (>= 10000)")
    parser.add_argument("--hand", default="shadow", choices=("shadow", "allegro"))
    parser.add_argument(
        "--rounds", type=int, default=5, help="interleaved rounds; the median of each is pooled"
    )
    parser.add_argument("--breakdown", action="store_true", help="also time the pieces of the wrapped path")
    args = parser.parse_args(argv)
    if args.calls < 10_000:
        parser.error("--calls must be at least 10000")

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hand = HandModel.shadow_hand() if args.hand == "shadow" else HandModel.allegro_hand()
    rng = np.random.default_rng(0)
    states = [(hand.random_configuration(rng), rng.uniform(-3, 3, hand.nv)) for _ in range(args.calls)]
    model, data = hand.model, hand.model.createData()

    def wrapped(q, v):
        hand.update(q, v)
        hand.mass_matrix()
        hand.gravity()

    def bare(q, v):
        pin.crba(model, data, q)
        pin.computeGeneralizedGravity(model, data, q)

    for fn in (wrapped, bare):  # warm-up
        for q, v in states[:500]:
            fn(q, v)

    per_round = max(args.calls // args.rounds, BATCH)
    wrapped_us, bare_us = [], []
    for r in range(args.rounds):
        chunk = states[r * per_round : (r + 1) * per_round] or states[:per_round]
        wrapped_us.append(_median_us(wrapped, chunk))
        bare_us.append(_median_us(bare, chunk))
    model_us, bare_med = float(np.median(wrapped_us)), float(np.median(bare_us))
    print(f"hand={hand.name} nv={hand.nv} calls={args.calls} per variant, pinocchio {pin.__version__}")

    if args.breakdown:
        lower = np.tril_indices(hand.nv, -1)
        fb, vdot, zero = np.frombuffer, np.vdot, np.zeros(hand.nv)
        a, w = rng.normal(size=hand.nv), rng.normal(size=hand.nv)
        M_fixed = data.M.copy()
        sym_label = f"symmetrise M (needed: {hand._symmetrize})"
        pieces = {
            "check_vector(q)+check_vector(v)": lambda q, v: (
                check_vector(q, hand.nv, "q"),
                check_vector(v, hand.nv, "v"),
            ),
            "read-only copies (frombuffer x2)": lambda q, v: (fb(q.tobytes()), fb(v.tobytes())),
            "finiteness: isfinite(vdot(q, v))": lambda q, v: math.isfinite(vdot(q, v)),
            "pin.crba": lambda q, v: pin.crba(model, data, q),
            "pin.computeGeneralizedGravity": lambda q, v: pin.computeGeneralizedGravity(model, data, q),
            sym_label: lambda q, v: data.M.__setitem__(lower, data.M.T[lower]),
            "M.copy() + g.copy()": lambda q, v: (data.M.copy(), data.g.copy()),
            "HandModel.update only": lambda q, v: hand.update(q, v),
            "mass_matrix() again (a copy)": lambda q, v: hand.mass_matrix(),
            "gravity() again (a copy)": lambda q, v: hand.gravity(),
            "M a + C w: coriolis + 2 products": lambda q, v: (
                M_fixed @ a + pin.computeCoriolisMatrix(model, data, q, v) @ w
            ),
            "M a + C w: 2 RNEA (bare)": lambda q, v: (
                pin.rnea(model, data, q, 0.5 * (v + w), a) - pin.rnea(model, data, q, 0.5 * (v - w), zero)
            ),
            "hand.inertial_torque(a, w)": lambda q, v: hand.inertial_torque(a, w),
        }
        for label, fn in pieces.items():
            print(f"  {label:<34} {_median_us(fn, states[:10_000]):7.2f} us")

    print(f"model_update_us={model_us:.3f} bare_pinocchio_us={bare_med:.3f} ratio={model_us / bare_med:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
