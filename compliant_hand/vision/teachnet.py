"""The TeachNet network (small width), its losses, and safetensors checkpoints.

Architecture per branch (robot = teacher, human = student; same structure, no shared
weights; inference uses the human branch only)::

    1x100x100 -> conv5x5/2 (c0) -> maxpool3/2            -> c0 x 25 x 25
    4 residual stages: x1 = conv3x3/2(in->c); x2 = conv3x3(x1); relu(x1 + x2)
                       widths c1..c4                       -> c4 x 2 x 2
    flatten -> FC (4*c4 -> 256) BN ReLU -> FC (256 -> 128): the 128-d embedding
    head: FC 128 -> 22 raw outputs y;  q = lo + y * (hi - lo)   [rad]

(every conv has BN + ReLU). Default widths 16/32/64/128/256: 1.48 M parameters per
branch, ~13 MMAC per image (the original: ~12.5 M parameters, ~0.8 GMAC). One 3x3 conv
per stage body instead of the original's two, to fit CPU training on 2 shared cores.

Losses (TeachNet "Hard-Early"): joint MSE [rad] per branch + MSE between the human
embedding and the *detached* robot embedding (weight ``w_cons``) + a joint-limit hinge
on both branches' outputs. ``model="human_only"`` keeps the human branch and its joint and
hinge losses only (the single-branch baseline).

Checkpoints are safetensors (never pickle) with a JSON sidecar: joint order (names),
output normalisation (lo/hi per joint), preprocessing version, data version, widths,
metrics. :func:`load_checkpoint` checks joint order and preprocessing against what the
caller expects and raises :class:`CheckpointMismatchError` naming the difference.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from torch import nn

from compliant_hand.exceptions import CompliantHandError, ModelLoadError
from compliant_hand.io import atomic_write_bytes, atomic_write_json
from compliant_hand.vision import TEACHNET_JOINTS

DEFAULT_WIDTHS = (16, 32, 64, 128, 256)
EMBED = 128
MODELS = ("two_branch", "human_only")
WEIGHTS_DIR = Path(__file__).parent / "weights"
SHIPPED = WEIGHTS_DIR / "teachnet_small.safetensors"
SHIPPED_BASELINE = WEIGHTS_DIR / "teachnet_human_only.safetensors"


class CheckpointMismatchError(CompliantHandError):
    """A checkpoint's joint order, preprocessing or architecture differs from what is expected."""


def _cbr(cin: int, cout: int, k: int, s: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, k, s, k // 2, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)
    )


class _Stage(nn.Module):
    def __init__(self, cin: int, cout: int, depth: int = 1):
        super().__init__()
        self.down = _cbr(cin, cout, 3, 2)
        self.body = nn.Sequential(*[_cbr(cout, cout, 3, 1) for _ in range(depth)])

    def forward(self, x):
        x1 = self.down(x)
        return torch.relu(x1 + self.body(x1))


class Branch(nn.Module):
    """Conv trunk -> 128-d embedding -> 22 raw joint outputs."""

    def __init__(self, widths=DEFAULT_WIDTHS, embed: int = EMBED, n_joints: int = 22):
        super().__init__()
        c0, *cs = widths
        layers = [_cbr(1, c0, 5, 2), nn.MaxPool2d(3, 2, 1)]
        cin = c0
        for c in cs:
            layers.append(_Stage(cin, c))
            cin = c
        self.trunk = nn.Sequential(*layers)
        with torch.no_grad():
            flat = self.trunk(torch.zeros(1, 1, 100, 100)).numel()
        self.encoder = nn.Sequential(
            nn.Flatten(),
            nn.Linear(flat, 256, bias=False),
            nn.BatchNorm1d(256),
            nn.ReLU(inplace=True),
            nn.Linear(256, embed),
        )
        self.head = nn.Linear(embed, n_joints)

    def forward(self, x):
        """(embedding (B, 128), raw outputs (B, 22)) of a batch of images."""
        e = self.encoder(self.trunk(x))
        return e, self.head(e)


class TeachNet(nn.Module):
    """Two-branch (or human-only) TeachNet; ``forward(human)`` -> q [rad] (B, 22)."""

    lo: torch.Tensor  # registered buffers
    hi: torch.Tensor

    def __init__(self, lo: np.ndarray, hi: np.ndarray, widths=DEFAULT_WIDTHS, model: str = "two_branch"):
        super().__init__()
        if model not in MODELS:
            raise CompliantHandError(f"model must be one of {MODELS}, got {model!r}")
        self.kind = model
        self.widths = tuple(int(w) for w in widths)
        self.human = Branch(self.widths)
        self.robot = Branch(self.widths) if model == "two_branch" else None
        self.register_buffer("lo", torch.as_tensor(np.asarray(lo), dtype=torch.float32))
        self.register_buffer("hi", torch.as_tensor(np.asarray(hi), dtype=torch.float32))

    def to_rad(self, y):
        """Raw outputs y -> joint angles q = lo + y (hi - lo) [rad]."""
        return self.lo + y * (self.hi - self.lo)

    def forward(self, human):
        """Joint angles (B, 22) [rad] from the human branch."""
        return self.to_rad(self.human(human)[1])

    def losses(self, human, robot, target, w_cons: float = 1.0, cons_mask=None) -> dict:
        """TeachNet's losses for one batch (dict of scalars; ``total`` is their sum).

        ``cons_mask`` (B,) bool: the samples whose robot image is from the human image's
        camera; the consistency loss is averaged over those only (default: all).
        """
        e_h, y_h = self.human(human)
        q_h = self.to_rad(y_h)
        out = {"joint_h": torch.mean((q_h - target) ** 2), "phys_h": self._hinge(q_h)}
        if self.robot is not None:
            e_r, y_r = self.robot(robot)
            q_r = self.to_rad(y_r)
            out["joint_r"] = torch.mean((q_r - target) ** 2)
            out["phys_r"] = self._hinge(q_r)
            d2 = ((e_h - e_r.detach()) ** 2).mean(dim=1)
            if cons_mask is not None:
                m = cons_mask.to(d2.dtype)
                d2 = d2 * m * (len(m) / m.sum().clamp(min=1.0))
            out["cons"] = w_cons * d2.mean()
        out["total"] = sum(out.values())
        return out

    def _hinge(self, q):
        return (torch.relu(self.lo - q) + torch.relu(q - self.hi)).sum(dim=1).mean()


def human_branch_parameters(net: TeachNet) -> int:
    """Number of parameters of the human (student) branch."""
    return sum(p.numel() for p in net.human.parameters())


def save_checkpoint(net: TeachNet, path: str | Path, meta: dict, *, half: bool = True) -> Path:
    """Write ``path`` (.safetensors) + ``path.with_suffix('.json')`` atomically."""
    from safetensors.torch import save

    path = Path(path)
    # inference needs the human branch only; the robot (teacher) branch stays in the run's last.*
    state = {
        k: (v.half() if half and v.is_floating_point() and k not in ("lo", "hi") else v).contiguous().cpu()
        for k, v in net.state_dict().items()
        if not k.startswith("robot.")
    }
    atomic_write_bytes(path, save(state))
    sidecar = dict(meta)
    sidecar.update(
        format="teachnet-safetensors-v1",
        model=net.kind,
        branches=["human"],
        widths=list(net.widths),
        joints=list(TEACHNET_JOINTS),
        lo=net.lo.tolist(),
        hi=net.hi.tolist(),
        dtype="float16" if half else "float32",
    )
    atomic_write_json(path.with_suffix(".json"), sidecar)
    return path


def load_checkpoint(
    path: str | Path = SHIPPED, *, joints=TEACHNET_JOINTS, preprocess: str | None = None, hand=None
) -> tuple[TeachNet, dict]:
    """Load a safetensors checkpoint and its sidecar (never pickle); eval mode, float32.

    Shipped checkpoints hold the human (student) branch only, so the returned net has
    ``robot=None`` whatever ``meta["model"]`` (the training set-up) says.

    Args:
        path: the ``.safetensors`` file; its sidecar is the same path with ``.json``.
        joints: the joint order the caller will read the outputs in.
        preprocess: the preprocessing version the caller uses (default: this package's).
        hand: optional HandModel; every checkpoint joint must exist in it (by name).

    Raises:
        ModelLoadError: missing/unreadable files.
        CheckpointMismatchError: joint order, preprocessing or tensor names/shapes differ.
    """
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    from compliant_hand.vision.render import PREPROCESS_VERSION

    path = Path(path)
    side = path.with_suffix(".json")
    if not path.exists() or not side.exists():
        raise ModelLoadError(f"checkpoint {path} or its sidecar {side.name} is missing")
    if path.suffix != ".safetensors":
        raise ModelLoadError(f"{path}: only .safetensors checkpoints are loaded (never pickle)")
    try:
        meta = json.loads(side.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ModelLoadError(f"{side.name}: bad JSON sidecar: {exc}") from None
    if not isinstance(meta, dict):
        raise ModelLoadError(f"{side.name}: the sidecar must be a JSON object, got {type(meta).__name__}")
    missing = [k for k in ("joints", "lo", "hi", "preprocess") if k not in meta]
    if missing:
        raise ModelLoadError(f"{side.name}: the sidecar lacks {missing}")
    want = list(joints)
    if not isinstance(meta["joints"], list) or not all(isinstance(n, str) for n in meta["joints"]):
        raise ModelLoadError(f"{side.name}: 'joints' must be a list of joint names")
    have = list(meta["joints"])
    if have != want:
        diff = [
            f"#{i}: checkpoint {a!r} vs expected {b!r}"
            for i, (a, b) in enumerate(zip(have + ["-"] * len(want), want + ["-"] * len(have), strict=False))
            if a != b
        ]
        raise CheckpointMismatchError(f"{path.name}: joint order differs: " + "; ".join(diff[:6]))
    want_pre = PREPROCESS_VERSION if preprocess is None else preprocess
    if meta.get("preprocess") != want_pre:
        raise CheckpointMismatchError(
            f"{path.name}: preprocessing differs: checkpoint {meta.get('preprocess')!r} "
            f"vs expected {want_pre!r}"
        )
    if hand is not None:
        missing = [n for n in have if n not in hand.joint_names]
        if missing:
            raise CheckpointMismatchError(f"{path.name}: joints not in {hand.name}: {missing}")
    try:
        state = load_file(str(path))
    except (SafetensorError, OSError) as exc:
        raise ModelLoadError(f"{path}: not a readable safetensors file: {exc}") from None
    try:
        lo = np.asarray(meta["lo"], dtype=np.float32)
        hi = np.asarray(meta["hi"], dtype=np.float32)
        if (
            lo.shape != (len(want),)
            or hi.shape != (len(want),)
            or not np.all(np.isfinite(lo) & np.isfinite(hi))
        ):
            raise ValueError(f"lo/hi must be {len(want)} finite numbers each")
        if not np.all(hi > lo):
            raise ValueError("every hi must exceed its lo")
        widths = meta.get("widths", DEFAULT_WIDTHS)
        if not (
            isinstance(widths, list | tuple)
            and len(widths) == 5
            and all(isinstance(w, int) and not isinstance(w, bool) and 1 <= w <= 4096 for w in widths)
        ):
            raise ValueError(f"widths must be 5 positive integers, got {widths!r}")
        net = TeachNet(lo, hi, widths=widths, model="human_only")
    except (TypeError, ValueError, RuntimeError) as exc:
        raise ModelLoadError(
            f"{side.name}: bad normalisation or architecture in the sidecar: {exc}"
        ) from None
    own = net.state_dict()
    bad = sorted(set(own) ^ set(state))
    if bad:
        raise CheckpointMismatchError(f"{path.name}: tensor names differ from the architecture: {bad[:6]}")
    shapes = [k for k in own if tuple(own[k].shape) != tuple(state[k].shape)]
    if shapes:
        raise CheckpointMismatchError(f"{path.name}: tensor shapes differ: {shapes[:6]}")
    net.load_state_dict({k: v.to(own[k].dtype) for k, v in state.items()})
    net.eval()
    return net, meta
