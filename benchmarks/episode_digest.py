"""Digest of the comparison's short episodes: did a behaviour-preserving change keep every bit?

Runs ``run_episode`` for every task × controller (seed 0, the scripted source: the
episodes of ``compliant-hand compare --tasks all --trials 1 --seed 0``) and writes, per
episode, the SHA-256 of every logged array and the metrics. Run it before and after a
change (speed work, restructuring) and compare the two files:

    python benchmarks/episode_digest.py --out /tmp/before.json      # on the old commit
    python benchmarks/episode_digest.py --check /tmp/before.json    # on the new one

``--check`` lists every array whose bytes differ and every metric that changed (with the
worst change), and exits 1 if anything differs. Digests are of this machine's floating
point: compare runs made on the same machine. Not a test (the 21 episodes take about half
a minute).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np

from compliant_hand.campaigns.grid import cached_task
from compliant_hand.controllers.registry import controller_config, from_config
from compliant_hand.rollout import run_episode
from compliant_hand.scenarios import ALL_TASKS
from compliant_hand.targets import make_source

CONTROLLERS = ("adaptive", "fixed", "position")


def digest(tasks, controllers, seed: int) -> dict:
    """``{"task/controller": {"arrays": {key: sha256}, "metrics": {...}}}`` for each episode."""
    out = {}
    for name in tasks:
        task = cached_task(name)
        for c in controllers:
            ctrl = from_config(c, task.hand, controller_config(c))
            log = run_episode(task, ctrl, make_source("scripted", task, seed=seed), seed=seed)
            arrays = {
                k: hashlib.sha256(np.ascontiguousarray(v).tobytes() + str(v.shape).encode()).hexdigest()
                for k, v in sorted(log.arrays.items())
            }
            out[f"{name}/{c}"] = {"arrays": arrays, "metrics": log.metrics}
            print(f"{name}/{c}: {len(arrays)} arrays", file=sys.stderr)
    return out


def compare(old: dict, new: dict) -> int:
    """Print what differs between two digests; the number of differences."""
    n = 0
    worst = 0.0
    for ep in sorted(set(old) | set(new)):
        if ep not in old or ep not in new:
            print(f"{ep}: only in {'the new' if ep in new else 'the old'} digest")
            n += 1
            continue
        a, b = old[ep], new[ep]
        for key in sorted(set(a["arrays"]) | set(b["arrays"])):
            if a["arrays"].get(key) != b["arrays"].get(key):
                print(f"{ep}: array {key} differs")
                n += 1
        for key in sorted(set(a["metrics"]) | set(b["metrics"])):
            x, y = a["metrics"].get(key), b["metrics"].get(key)
            if x is None or y is None:
                print(f"{ep}: metric {key} only in one digest")
                n += 1
            elif not (x == y or (math.isnan(x) and math.isnan(y))):
                worst = max(worst, abs(x - y))
                print(f"{ep}: metric {key} {x!r} -> {y!r}")
                n += 1
    print(f"{n} differences; worst metric change {worst:g}")
    return n


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="write the digest here (JSON)")
    parser.add_argument("--check", type=Path, help="compare with this earlier digest; exit 1 if different")
    parser.add_argument("--tasks", default="all", help="comma list of tasks, or 'all' (default)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.out is None and args.check is None:
        parser.error("give --out FILE, --check FILE, or both")
    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    tasks = list(ALL_TASKS) if tasks == ["all"] else tasks
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        new = digest(tasks, CONTROLLERS, args.seed)
    if args.out is not None:
        args.out.write_text(json.dumps(new, indent=1, sort_keys=True))
        print(f"digest of {len(new)} episodes: {args.out}")
    if args.check is not None:
        return 1 if compare(json.loads(args.check.read_text()), new) else 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
