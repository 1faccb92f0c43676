"""Summary of the TeachNet v3 runs: mean +- std over seeds per model, and a verdict.

    .venv/bin/python benchmarks/teachnet_v3_summary.py runs/eval [--shipped runs/eval/shipped.json]

Reads ``tn3_{two_branch,human_only}_s{SEED}.json`` (``teachnet eval`` outputs with
``--task-poses``) and prints, per model, the held-out-subject mean error, acc@0.2 and the
task-pose mean (against the retargeted labels and against the demonstrator's key poses),
as mean +- std over the seeds; then whether the two-branch model's advantage exceeds the
seed-to-seed spread. Writes ``summary.json`` next to the inputs.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

MODELS = ("two_branch", "human_only")


def _row(d: dict) -> dict:
    tp = d.get("task_poses", {}).get("model", {})
    m = d["model"]
    return {
        "heldout_mean": m["mean"],
        "heldout_acc@0.2": m["acc"]["0.2"],
        "task_mean": tp.get("mean", float("nan")),
        "task_mean_vs_demonstrator": tp.get("vs_demonstrator", {}).get("mean", float("nan")),
    }


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("folder")
    p.add_argument("--shipped", default=None)
    args = p.parse_args()
    folder = Path(args.folder)
    out: dict = {}
    for model in MODELS:
        rows = {
            f.stem.rsplit("_s", 1)[1]: _row(json.loads(f.read_text()))
            for f in sorted(folder.glob(f"tn3_{model}_s*.json"))
        }
        if not rows:
            continue
        keys = next(iter(rows.values())).keys()
        out[model] = {
            "seeds": sorted(rows),
            **{
                k: {
                    "mean": round(float(np.mean([r[k] for r in rows.values()])), 5),
                    "std": round(
                        float(np.std([r[k] for r in rows.values()], ddof=1)) if len(rows) > 1 else 0.0, 5
                    ),
                }
                for k in keys
            },
        }
    if args.shipped and Path(args.shipped).exists():
        out["shipped"] = _row(json.loads(Path(args.shipped).read_text()))
    for model, r in out.items():
        if model == "shipped":
            print(f"{'shipped (v2)':<14} " + "  ".join(f"{k} {v:.4f}" for k, v in r.items()))
            continue
        print(
            f"{model:<14} seeds {','.join(r['seeds'])}: "
            + "  ".join(f"{k} {r[k]['mean']:.4f} ± {r[k]['std']:.4f}" for k in r if k != "seeds")
        )
    if all(m in out for m in MODELS):
        a, b = out["two_branch"]["heldout_mean"], out["human_only"]["heldout_mean"]
        diff = b["mean"] - a["mean"]
        spread = float(np.hypot(a["std"], b["std"]))
        n = min(len(out[m]["seeds"]) for m in MODELS)
        if n < 3:
            verdict = f"only {n} seed(s) per model: no verdict yet"
        elif diff > 2 * spread:
            verdict = f"the consistency loss helps: two-branch {diff:.4f} rad better"
            verdict += f" (> 2x the seed spread {spread:.4f})"
        elif diff < -2 * spread:
            verdict = f"the consistency loss hurts: two-branch {-diff:.4f} rad worse"
            verdict += f" (> 2x the seed spread {spread:.4f})"
        else:
            verdict = (
                f"no measurable effect: difference {diff:+.4f} rad within 2x the seed spread {spread:.4f}"
            )
        out["verdict"] = verdict
        print(verdict)
    (folder / "summary.json").write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
