"""``compliant-hand teachnet {dataset,train,eval}`` (needs the ``vision`` extra)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from compliant_hand.cli.common import require_extra


def _needs_vision(func):
    def run(args: argparse.Namespace) -> int:
        require_extra("vision", f"teachnet {args.teachnet_command}")
        return func(args)

    return run


def _dataset(args: argparse.Namespace) -> int:
    from compliant_hand.vision.dataset import build_dataset

    t0 = time.time()
    m = build_dataset(
        args.out, args.pairs, workers=args.workers, per_subject=args.per_subject, seed=args.seed
    )
    splits: dict[str, int] = {}
    for v in m["shards"].values():
        splits[v["split"]] = splits.get(v["split"], 0) + v["frames"]
    print(
        f"{m['frames']} pairs in {len(m['shards'])} shards ({splits}) in {args.out}; {time.time() - t0:.0f} s"
    )
    return 0


def _train(args: argparse.Namespace) -> int:
    from compliant_hand.vision.train import train

    t0 = time.time()
    meta = train(
        args.data,
        args.out,
        epochs=args.epochs,
        seed=args.seed,
        model=args.model,
        threads=args.threads,
        max_train=args.max_train,
    )
    print(
        f"best val MAE {meta['metrics']['val_mae']:.4f} rad at epoch {meta['metrics']['best_epoch']}; "
        f"checkpoint {Path(args.out) / 'best.safetensors'}; {time.time() - t0:.0f} s this call"
    )
    return 0


def _eval(args: argparse.Namespace) -> int:
    from compliant_hand.io import atomic_write_json, load_npz
    from compliant_hand.vision.evaluate import evaluate_checkpoint, format_table

    if str(args.data).endswith(".npz"):
        d = load_npz(args.data)
    else:
        from compliant_hand.vision.dataset import load_split

        d = load_split(args.data, args.split)
    results = {"model": evaluate_checkpoint(args.checkpoint, d["human"], d["joints"])}
    if args.baseline:
        results["baseline"] = evaluate_checkpoint(args.baseline, d["human"], d["joints"])
    print(f"{len(d['joints'])} frames ({args.split} subjects of {args.data}); MAE [rad] per joint")
    print(format_table(results))
    out = (
        Path(args.json)
        if args.json
        else Path(args.checkpoint).with_name(Path(args.checkpoint).stem + "_eval.json")
    )
    atomic_write_json(out, {"data": str(args.data), "split": args.split, **results})
    print(f"wrote {out}")
    return 0


def register(subparsers) -> None:
    """Add the ``teachnet`` subcommand (dataset / train / eval) to ``subparsers``."""
    p = subparsers.add_parser("teachnet", help="TeachNet: synthetic data, training, evaluation")
    sub = p.add_subparsers(dest="teachnet_command", required=True)
    d = sub.add_parser("dataset", help="generate paired human/robot depth data (resumable)")
    d.add_argument("--pairs", type=int, required=True)
    d.add_argument("--out", required=True)
    d.add_argument("--workers", type=int, default=1)
    d.add_argument("--per-subject", type=int, default=200, help="frames per subject (= per shard)")
    d.add_argument("--seed", type=int, default=0)
    d.set_defaults(func=_needs_vision(_dataset))
    t = sub.add_parser("train", help="train TeachNet or the human-only baseline (resumable)")
    t.add_argument("--data", required=True)
    t.add_argument("--out", required=True)
    t.add_argument("--epochs", type=int, default=10)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--model", choices=("two_branch", "human_only"), default="two_branch")
    t.add_argument("--threads", type=int, default=2)
    t.add_argument("--max-train", type=int, default=None)
    t.set_defaults(func=_needs_vision(_train))
    e = sub.add_parser("eval", help="per-joint MAE and acc@0.1..0.4 on held-out subjects")
    e.add_argument("--data", required=True, help="dataset folder or a test-set .npz")
    e.add_argument("--checkpoint", required=True)
    e.add_argument("--baseline", default=None)
    e.add_argument("--split", default="test")
    e.add_argument("--json", default=None)
    e.set_defaults(func=_needs_vision(_eval))
