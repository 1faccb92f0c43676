"""TeachNet on CPU with 2 threads, batch 1: median ms per frame for preprocessing, the human
branch (inference), and rendering one human depth frame. Not a timed test.

    .venv/bin/python benchmarks/bench_teachnet.py [--checkpoint PATH] [--frames N] [--write-latency]

The line before the last: ``vision_latency_ms=<float>``, the median of one whole vision
stage (render + sensor noise + preprocess + inference) of a held-out subject's hand.
``--write-latency`` stores it (rounded to 0.1 ms) as ``vision_latency_ms`` in the
checkpoint's JSON sidecar: the ``teachnet`` target source applies that constant latency
in simulated time (reproducible trials).

Last line: ``infer_ms=<float> preprocess_ms=<float> render_ms=<float>``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch


def _median_ms(fn, n: int) -> float:
    fn()
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1000.0 * float(np.median(times))


def main() -> None:
    from compliant_hand.vision import human_hand as hh
    from compliant_hand.vision import render as R
    from compliant_hand.vision.teachnet import SHIPPED, load_checkpoint

    p = argparse.ArgumentParser()
    p.add_argument("--checkpoint", default=str(SHIPPED))
    p.add_argument("--frames", type=int, default=100)
    p.add_argument("--write-latency", action="store_true", help="store vision_latency_ms in the sidecar")
    args = p.parse_args()
    torch.set_num_threads(2)
    net, _ = load_checkpoint(args.checkpoint)
    human = R.HumanRenderer()
    rng = np.random.default_rng(0)
    shape = hh.HandShape.average()
    kp = hh.keypoints(shape, hh.KEY_POSES["relaxed"])
    cam = R.Camera()
    render_ms = _median_ms(lambda: human.render(kp, cam), args.frames)
    depth = R.add_sensor_noise(human.render(kp, cam), rng)
    preprocess_ms = _median_ms(lambda: R.preprocess(depth), args.frames)
    x = torch.from_numpy(R.preprocess(depth))[None, None]

    def infer():
        with torch.no_grad():
            net(x)

    infer_ms = _median_ms(infer, args.frames)

    def stage():
        img = R.preprocess(R.add_sensor_noise(human.render(kp, cam), rng))
        with torch.no_grad():
            net(torch.from_numpy(img)[None, None])

    latency_ms = _median_ms(stage, args.frames)
    print(f"threads={torch.get_num_threads()} image={R.IMAGE_SIZE}x{R.IMAGE_SIZE} frames={args.frames}")
    if args.write_latency:
        import json
        from pathlib import Path

        from compliant_hand.io import atomic_write_json

        side = Path(args.checkpoint).with_suffix(".json")
        meta = json.loads(side.read_text())
        meta["vision_latency_ms"] = round(latency_ms, 1)
        meta["vision_latency_note"] = (
            "median of render + sensor noise + preprocess + inference, batch 1, 2 CPU threads, "
            "benchmarks/bench_teachnet.py --write-latency on the shared 2-core machine; applied "
            "as a constant in simulated time by the teachnet target source"
        )
        atomic_write_json(side, meta)
        print(f"wrote vision_latency_ms={meta['vision_latency_ms']} to {side}")
    print(f"vision_latency_ms={latency_ms:.3f}")
    print(f"infer_ms={infer_ms:.3f} preprocess_ms={preprocess_ms:.3f} render_ms={render_ms:.3f}")


if __name__ == "__main__":
    main()
