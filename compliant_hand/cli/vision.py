"""``compliant-hand teachnet {dataset,train,eval}`` (needs the ``vision`` extra)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from compliant_hand.cli.common import at_least, out_dir, out_file, positive_int, require_extra
from compliant_hand.cli.executor import add_executor_arguments, executor_from_args
from compliant_hand.exceptions import CompliantHandError

#: The dataset splits (``compliant_hand.vision.dataset.SPLITS``).
SPLITS = ("train", "val", "test")
#: Training batch size (``compliant_hand.vision.train.BATCH``): the fewest training frames.
BATCH = 64
DEFAULT_EVAL_JSON = "out/teachnet_eval.json"
DEFAULT_TASK_POSES = "data/teachnet_task_poses.npz"


def _needs_vision(func, check=None):
    """``func`` after ``check(args)`` (input checks that need no torch) and the vision extra check."""

    def run(args: argparse.Namespace) -> int:
        if check is not None:
            check(args)
        require_extra("vision", f"teachnet {args.teachnet_command}")
        return func(args)

    return run


def _dataset(args: argparse.Namespace) -> int:
    from compliant_hand.vision.dataset import build_dataset

    t0 = time.time()
    m = build_dataset(
        args.out,
        args.pairs,
        workers=args.workers,
        per_subject=args.per_subject,
        seed=args.seed,
        views=args.views,
        executor=executor_from_args(args),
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


def _test_set(path: str) -> dict:
    """The arrays of a test-set ``.npz`` (``human`` uint8 images, ``joints``), checked."""
    import numpy as np

    from compliant_hand.io import load_npz

    d = load_npz(path)
    missing = [k for k in ("human", "joints") if k not in d]
    if missing:
        raise CompliantHandError(
            f"{path} is not a TeachNet test set: no {' or '.join(missing)} array "
            "(make one with compliant_hand.vision.dataset.export_testset, or pass a dataset folder)"
        )
    human, joints = d["human"], d["joints"]
    if human.ndim != 3 or human.dtype != np.uint8 or joints.ndim != 2 or len(human) != len(joints):
        raise CompliantHandError(
            f"{path}: expected human (n, H, W) uint8 and joints (n, 22), got human {human.shape} "
            f"{human.dtype} and joints {joints.shape}"
        )
    if len(joints) == 0:
        raise CompliantHandError(f"{path}: the test set is empty")
    return d


def _check_train(args: argparse.Namespace) -> None:
    """The dataset has a manifest and at least one batch of training frames (before torch loads)."""
    import json

    manifest = Path(args.data) / "manifest.json"
    if not manifest.is_file():
        raise CompliantHandError(
            f"--data {args.data}: no manifest.json (make the data with `compliant-hand teachnet dataset`)"
        )
    try:
        shards = json.loads(manifest.read_text())["shards"].values()
        frames = sum(int(v["frames"]) for v in shards if v["split"] == "train")
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise CompliantHandError(f"{manifest} is not a dataset manifest ({exc})") from None
    if args.max_train is not None:
        frames = min(frames, args.max_train)
    if frames < BATCH:
        raise CompliantHandError(
            f"--data {args.data}: {frames} training frames, fewer than one batch ({BATCH}); "
            "make more with `compliant-hand teachnet dataset --pairs N`"
        )


def _check_eval(args: argparse.Namespace) -> None:
    """The test-set ``.npz`` and ``--split`` are checked before torch is imported."""
    for option, path in (("--checkpoint", args.checkpoint), ("--baseline", args.baseline)):
        if path is not None and not Path(path).is_file():
            raise CompliantHandError(f"{option} {path}: no such file")
    if args.task_poses is not None:
        tp = Path(args.task_poses)
        if tp.is_dir():
            raise CompliantHandError(f"--task-poses {tp} is a folder, not a task-pose .npz")
        if tp.exists():
            d = _test_set(str(tp))
            if "task_joints" not in d or "task" not in d:
                raise CompliantHandError(
                    f"--task-poses {tp} is not a task-pose set (no task_joints/task arrays); "
                    "delete it to rebuild"
                )
    if args.data is None:
        if args.task_poses is None:
            raise CompliantHandError("give --data (dataset folder or test-set .npz), --task-poses, or both")
        if args.split is not None:
            raise CompliantHandError("--split needs --data (a dataset folder)")
        return
    if str(args.data).endswith(".npz"):
        if args.split not in (None, "test"):
            raise CompliantHandError(
                f"--split {args.split}: an .npz is one test set without splits; pass a dataset folder"
            )
        args.test_set = _test_set(args.data)
    elif not Path(args.data).is_dir():
        raise CompliantHandError(f"--data {args.data}: neither a dataset folder nor a test-set .npz")


def _eval_set(args, checkpoint: str, d: dict, what: str, prefix: Path, extra=None) -> dict:
    """Evaluate the checkpoint (and the baseline) on one set; print the table, plot the curves."""
    from compliant_hand.vision.curves import plot
    from compliant_hand.vision.evaluate import evaluate_checkpoint, format_table

    results = {"model": evaluate_checkpoint(checkpoint, d["human"], d["joints"], extra)}
    if args.baseline:
        results["baseline"] = evaluate_checkpoint(args.baseline, d["human"], d["joints"], extra)
    print(f"{len(d['joints'])} {what}; MAE [rad] per joint")
    print(format_table(results))
    pngs = plot(results, prefix, title=f"{len(d['joints'])} {what}")
    print("curves: " + ", ".join(str(p) for p in pngs))
    return results


def _eval(args: argparse.Namespace) -> int:
    from compliant_hand.io import atomic_write_json
    from compliant_hand.vision.teachnet import SHIPPED

    checkpoint = args.checkpoint or str(SHIPPED)
    prefix = Path(args.json).with_suffix("")
    out: dict = {"checkpoint": checkpoint}
    if args.data is not None:
        out.update(_eval_heldout(args, checkpoint, prefix))
    if args.task_poses is not None:
        out["task_poses"] = _eval_task_poses(args, checkpoint, prefix)
    path = atomic_write_json(args.json, out)
    print(f"wrote {path}")
    return 0


def _eval_task_poses(args, checkpoint: str, prefix: Path) -> dict:
    import json

    import numpy as np

    from compliant_hand.targets.keypoints import task_human_poses
    from compliant_hand.vision.task_poses import load_or_build, per_task
    from compliant_hand.vision.teachnet import load_checkpoint
    from compliant_hand.vision.train import predict

    d = load_or_build(args.task_poses, task_human_poses)
    skipped = json.loads(str(d["skipped"]))
    if skipped:
        print(f"task-pose set: tasks skipped (did not load when the set was built): {sorted(skipped)}")
    what = f"task-pose frames ({len(set(d['task'].tolist()))} tasks, held-out subjects and cameras)"
    results = _eval_set(
        args,
        checkpoint,
        d,
        what,
        prefix.parent / f"{prefix.name}_task_poses",
        {"vs_demonstrator": d["task_joints"]},
    )
    for label, path in (("model", checkpoint), ("baseline", args.baseline)):
        if path:
            net, _ = load_checkpoint(path)
            results[label]["per_task"] = per_task(predict(net, d["human"]), d)
    m = results["model"]
    print(
        f"task poses: mean {m['mean']:.4f} rad vs the retargeted labels, "
        f"{m['vs_demonstrator']['mean']:.4f} rad vs the demonstrator's key poses"
    )
    return {
        "file": str(args.task_poses),
        "skipped": skipped,
        "frames": int(np.asarray(d["joints"]).shape[0]),
        **results,
    }


def _eval_heldout(args: argparse.Namespace, checkpoint: str, prefix: Path) -> dict:
    if str(args.data).endswith(".npz"):
        d = args.test_set
        what = f"frames of {args.data}"
    else:
        from compliant_hand.vision.dataset import load_split

        split = args.split or "test"
        d = load_split(args.data, split)
        what = f"frames ({split} subjects of {args.data})"
    results = _eval_set(args, checkpoint, d, what, prefix)
    version = d.get("manifest_version", d.get("data_version"))
    return {
        "data": str(args.data),
        "split": args.split or "test",
        "data_version": None if version is None else str(version),
        **results,
    }


def register(subparsers) -> None:
    """Add the ``teachnet`` subcommand (dataset / train / eval) to ``subparsers``."""
    p = subparsers.add_parser(
        "teachnet", help="TeachNet: synthetic data, training, evaluation (vision extra)"
    )
    sub = p.add_subparsers(dest="teachnet_command", required=True, metavar="COMMAND")
    d = sub.add_parser("dataset", help="generate paired human/robot depth data (resumable)")
    d.add_argument("--pairs", type=positive_int, required=True, metavar="N", help="image pairs to generate")
    d.add_argument(
        "--out", type=out_dir, required=True, metavar="DIR", help="dataset folder (resumes if it exists)"
    )
    d.add_argument("--workers", type=positive_int, default=1, metavar="N", help="worker processes")
    d.add_argument(
        "--per-subject", type=positive_int, default=200, metavar="N", help="frames per subject (= per shard)"
    )
    d.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the subjects and poses")
    d.add_argument(
        "--views",
        type=positive_int,
        default=3,
        metavar="N",
        help="robot views per pair (view 0 = the human's camera)",
    )
    add_executor_arguments(d)
    d.set_defaults(func=_needs_vision(_dataset))
    t = sub.add_parser("train", help="train TeachNet or the human-only baseline (resumable)")
    t.add_argument("--data", required=True, metavar="DIR", help="dataset folder (from `teachnet dataset`)")
    t.add_argument(
        "--out", type=out_dir, required=True, metavar="DIR", help="run folder (resumes if it holds a run)"
    )
    t.add_argument(
        "--epochs", type=positive_int, default=10, metavar="N", help="passes over the training set"
    )
    t.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the weights and the shuffling")
    t.add_argument(
        "--model",
        choices=("two_branch", "human_only"),
        default="two_branch",
        help="two_branch = TeachNet (human + robot branch); human_only = the baseline",
    )
    t.add_argument(
        "--threads", type=positive_int, default=2, metavar="N", help="torch CPU threads (at most 2)"
    )
    t.add_argument(
        "--max-train",
        type=at_least(BATCH, f"one batch of {BATCH} frames"),
        default=None,
        metavar="N",
        help=f"use only the first N training frames, N >= {BATCH} (default: all)",
    )
    t.set_defaults(func=_needs_vision(_train, _check_train))
    e = sub.add_parser(
        "eval",
        help="per-joint MAE, acc@0.1..0.3 and TeachNet's max/mean-error curves (PNG + JSON) "
        "on held-out subjects",
    )
    e.add_argument(
        "--data",
        default=None,
        metavar="PATH",
        help="dataset folder or a test-set .npz (default: none; give --data, --task-poses or both)",
    )
    e.add_argument(
        "--task-poses",
        nargs="?",
        const=DEFAULT_TASK_POSES,
        default=None,
        metavar="FILE",
        help="also evaluate on the tasks' key poses rendered from held-out subjects and cameras "
        f"(built and cached in FILE if missing; default {DEFAULT_TASK_POSES})",
    )
    e.add_argument(
        "--checkpoint",
        default=None,
        metavar="FILE",
        help="TeachNet .safetensors checkpoint (default: the shipped weights, vision/weights/teachnet_small)",
    )
    e.add_argument(
        "--baseline", default=None, metavar="FILE", help="a second checkpoint to compare (default: none)"
    )
    e.add_argument(
        "--split",
        choices=SPLITS,
        default=None,
        help="subjects of a dataset folder to evaluate on (default: test; an .npz is a test set)",
    )
    e.add_argument(
        "--json",
        type=out_file,
        default=DEFAULT_EVAL_JSON,
        metavar="FILE",
        help="where to write the results; the curves go next to it as "
        "FILE_{max_error,mean_error,per_joint}.png",
    )
    e.set_defaults(func=_needs_vision(_eval, _check_eval))
