"""TeachNet offline: rendered human hand poses -> depth images -> TeachNet -> Shadow joint targets.

    python examples/teachnet_offline.py --headless --steps 30

Sweeps the human hand model through its key poses (open, fist, pinch, ...) at camera rate,
renders each frame as a depth image, reads it with the shipped TeachNet, and compares the
predicted Shadow joints with the retargeting of the same human pose (what TeachNet was
trained to output). Needs the ``vision`` extra.
"""

import argparse

import numpy as np

from compliant_hand import HandModel
from compliant_hand.targets.teachnet import TeachNetTargetSource
from compliant_hand.vision import TEACHNET_JOINTS
from compliant_hand.vision import human_hand as hh
from compliant_hand.vision.retarget import Retargeter


def main(argv=None) -> float:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--headless", action="store_true", help="no viewer (this example opens none)")
    parser.add_argument("--steps", type=int, default=60, help="camera frames (30 Hz)")
    args = parser.parse_args(argv)

    hand = HandModel.shadow_hand()
    source = TeachNetTargetSource(hand=hand, noise=True, seed=0)  # the shipped weights
    retargeter = Retargeter(hand)
    joints = [hand.joint_index(n) for n in TEACHNET_JOINTS]
    names = list(hh.KEY_POSES)
    errors = []
    for k in range(args.steps):
        t = k / source.rate
        s = (k / max(args.steps - 1, 1)) * (len(names) - 1)  # walk through the key poses
        a = int(min(np.floor(s), len(names) - 2))
        w = s - a
        pose = (1 - w) * hh.KEY_POSES[names[a]] + w * hh.KEY_POSES[names[a + 1]]
        q = source.target(pose, t)
        if q is None:
            print(f"frame {k}: no hand in range")
            continue
        truth = retargeter.retarget(hh.keypoints(source.shape, pose)).q
        errors.append(np.abs(q[joints] - truth[joints]))
    err = np.array(errors)
    print(f"{len(err)} frames, {source.no_hand} without a hand; mean |error| {err.mean():.3f} rad, "
          f"frames with every joint < 0.2 rad: {np.mean(err.max(axis=1) < 0.2):.0%}, "
          f"inference {1e3 * source.last_latency_s:.1f} ms/frame (render + preprocess + net)")  # fmt: skip
    return float(err.mean())


if __name__ == "__main__":
    main()
