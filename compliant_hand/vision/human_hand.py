"""A parametric human hand: 21 keypoints (BigHand order), per-subject shape, pose prior.

Torch-free. The hand frame has its origin at the wrist, +z along the middle finger,
the palmar side towards -y and the thumb on +x, i.e. the same convention as the
Shadow hand in :mod:`compliant_hand.sim.scene` (so a human pose seen from the
Shadow's camera looks like the Shadow in the same pose).

Keypoint order (BigHand / HANDS'17): 0 wrist; 1-5 MCP of thumb, index, middle, ring,
pinky; then per finger (T, I, M, R, P) its PIP, DIP, TIP (6-8 thumb, 9-11 index, ...).
For the thumb "MCP" is the carpometacarpal base, "PIP" the anatomical MCP and "DIP"
the interphalangeal joint, as in BigHand.

Pose vector (20 values, radians): for each of index, middle, ring, pinky
``[abduction, MCP flexion, PIP flexion, DIP flexion]``, then thumb
``[CMC abduction, CMC flexion, MCP flexion, IP flexion]``.

The proportions are anthropometric (a template after published segment-length ratios,
hand length 0.16-0.21 m) and deliberately *not* the Shadow's: the Shadow is about
1.1-1.2x an average hand with longer proximal phalanges, which is the domain gap
TeachNet is meant to bridge.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from compliant_hand.exceptions import InvalidParameterError, InvalidStateError

FINGERS = ("thumb", "index", "middle", "ring", "pinky")
KEYPOINT_NAMES = (
    "wrist",
    "TMCP",
    "IMCP",
    "MMCP",
    "RMCP",
    "PMCP",
    "TPIP",
    "TDIP",
    "TTIP",
    "IPIP",
    "IDIP",
    "ITIP",
    "MPIP",
    "MDIP",
    "MTIP",
    "RPIP",
    "RDIP",
    "RTIP",
    "PPIP",
    "PDIP",
    "PTIP",
)
N_KEYPOINTS = 21
N_POSE = 20
POSE_NAMES = tuple(
    f"{f}_{j}" for f in ("index", "middle", "ring", "pinky") for j in ("abd", "mcp", "pip", "dip")
) + ("thumb_cmc_abd", "thumb_cmc_flex", "thumb_mcp", "thumb_ip")

_D = np.deg2rad
# anatomical limits per pose entry
POSE_LOWER = np.array([_D(-20), 0.0, 0.0, 0.0] * 4 + [_D(-15), _D(-20), 0.0, _D(-10)])
POSE_UPPER = np.array([_D(20), _D(90), _D(110), _D(80)] * 4 + [_D(60), _D(60), _D(60), _D(80)])
_SPLAY = {"index": 0.10, "middle": 0.0, "ring": -0.09, "pinky": -0.20}  # rest fan about the palm normal

# (finger index in FINGERS, keypoint ids MCP, PIP, DIP, TIP)
CHAINS = {
    "thumb": (1, 6, 7, 8),
    "index": (2, 9, 10, 11),
    "middle": (3, 12, 13, 14),
    "ring": (4, 15, 16, 17),
    "pinky": (5, 18, 19, 20),
}


def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


@dataclass(frozen=True)
class HandShape:
    """One subject's hand geometry (metres). Build with :meth:`sample` or :meth:`average`."""

    hand_length: float
    palm_width: float
    palm_thickness: float
    mcp: dict  # finger -> (x, y, z) of the MCP (thumb: CMC) in the hand frame
    bones: dict  # finger -> (proximal, middle, distal) lengths (thumb: metacarpal, proximal, distal)
    radius: dict  # finger -> capsule radius
    forearm_radius: float

    @classmethod
    def average(cls) -> HandShape:
        """The mean adult hand (length 0.185 m, no jitter)."""
        return cls.sample(None)

    @classmethod
    def sample(cls, rng: np.random.Generator | None) -> HandShape:
        """A random adult hand (``rng=None``: the mean hand, length 0.185 m)."""

        def jit(scale: float = 0.1) -> float:
            return 1.0 if rng is None else float(rng.uniform(1 - scale, 1 + scale))

        length = 0.185 if rng is None else float(rng.uniform(0.16, 0.21))
        width = 0.45 * length * jit(0.08)
        palm_len = 0.53 * length * jit(0.05)  # wrist -> middle MCP
        middle_len = 0.43 * length * jit(0.05)
        finger_len = {
            "index": 0.93 * middle_len * jit(0.04),
            "middle": middle_len,
            "ring": 0.95 * middle_len * jit(0.04),
            "pinky": 0.77 * middle_len * jit(0.05),
        }
        mcp_z = {"index": 0.96, "middle": 1.0, "ring": 0.95, "pinky": 0.86}
        mcp_x = {"index": 0.36, "middle": 0.12, "ring": -0.12, "pinky": -0.34}
        mcp, bones, radius = {}, {}, {}
        r0 = 0.045 * length * jit(0.08)
        for f in ("index", "middle", "ring", "pinky"):
            mcp[f] = (mcp_x[f] * width, 0.0, mcp_z[f] * palm_len * jit(0.02))
            L = finger_len[f]
            p, m = 0.46 * jit(0.06), 0.30 * jit(0.06)
            d = 1.0 - 0.46 - 0.30
            s = L / (p + m + d)
            bones[f] = (p * s, m * s, d * s)
            radius[f] = r0 * (0.85 if f == "pinky" else 1.0)
        mcp["thumb"] = (0.30 * width * jit(0.1), -0.012 * jit(0.2), 0.16 * palm_len * jit(0.15))
        bones["thumb"] = (0.25 * length * jit(0.08), 0.17 * length * jit(0.08), 0.13 * length * jit(0.08))
        radius["thumb"] = r0 * 1.1
        return cls(
            hand_length=length,
            palm_width=width,
            palm_thickness=0.14 * width * jit(0.1) * 2.0,
            mcp=mcp,
            bones=bones,
            radius=radius,
            forearm_radius=0.33 * width * jit(0.05),
        )

    def to_dict(self) -> dict:
        """Plain-dict form (JSON-serialisable)."""
        return asdict(self)


def _thumb_rest() -> np.ndarray:
    z = np.array([0.55, -0.35, 0.76])
    z /= np.linalg.norm(z)
    y = np.array([1.0, 0.7, 0.0])
    y -= y.dot(z) * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return np.column_stack([x, y, z])


_THUMB_R0 = _thumb_rest()


def check_pose(pose: np.ndarray) -> np.ndarray:
    """Validate a 20-value human pose (shape, finiteness); returns it as float."""
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (N_POSE,):
        raise InvalidStateError(f"human pose must have shape ({N_POSE},), got {pose.shape}")
    if not np.all(np.isfinite(pose)):
        raise InvalidStateError("human pose has non-finite entries")
    return pose


def keypoints(shape: HandShape, pose: np.ndarray) -> np.ndarray:
    """The 21 keypoints (21, 3) in the hand frame [m] for a 20-value pose (clipped to limits)."""
    pose = np.clip(check_pose(pose), POSE_LOWER, POSE_UPPER)
    kp = np.zeros((N_KEYPOINTS, 3))
    for i, f in enumerate(("index", "middle", "ring", "pinky")):
        abd, mcp, pip, dip = pose[4 * i : 4 * i + 4]
        ids = CHAINS[f]
        base = np.array(shape.mcp[f])
        R = _ry(_SPLAY[f] + abd) @ _rx(mcp)
        p1 = base + R[:, 2] * shape.bones[f][0]
        R = R @ _rx(pip)
        p2 = p1 + R[:, 2] * shape.bones[f][1]
        R = R @ _rx(dip)
        p3 = p2 + R[:, 2] * shape.bones[f][2]
        kp[list(ids)] = [base, p1, p2, p3]
    cabd, cflex, tmcp, tip = pose[16:20]
    base = np.array(shape.mcp["thumb"])
    R = _THUMB_R0 @ _ry(cabd) @ _rx(cflex)
    p1 = base + R[:, 2] * shape.bones["thumb"][0]
    R = R @ _rx(tmcp)
    p2 = p1 + R[:, 2] * shape.bones["thumb"][1]
    R = R @ _rx(tip)
    p3 = p2 + R[:, 2] * shape.bones["thumb"][2]
    kp[list(CHAINS["thumb"])] = [base, p1, p2, p3]
    return kp


def _keypose(idx_mid_ring_pinky: tuple, thumb: tuple, abd: tuple = (0.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    out = []
    for a, (m, p, d) in zip(abd, idx_mid_ring_pinky, strict=False):
        out += [_D(a), _D(m), _D(p), _D(d)]
    return np.array(out + [_D(v) for v in thumb])


# grasp / gesture / task key poses (degrees in the table, radians in the arrays)
KEY_POSES = {
    "open": _keypose(((5, 5, 3),) * 4, (10, 0, 5, 5), (5, 0, -5, -10)),
    "relaxed": _keypose(((25, 30, 20),) * 4, (20, 10, 15, 15)),
    "fist": _keypose(((85, 100, 60),) * 4, (20, 45, 40, 40)),
    "point": _keypose(((5, 5, 3), (85, 100, 60), (85, 100, 60), (85, 100, 60)), (15, 40, 30, 30)),
    "pinch": _keypose(((45, 45, 30), (20, 15, 10), (15, 10, 8), (10, 8, 5)), (45, 35, 20, 20)),
    "tripod": _keypose(((45, 45, 30), (45, 50, 30), (10, 10, 5), (10, 10, 5)), (45, 35, 25, 25)),
    "power_ball": _keypose(
        ((45, 50, 35), (45, 55, 35), (45, 50, 35), (45, 45, 30)), (50, 25, 20, 25), (-8, 0, 5, 12)
    ),
    "cylinder": _keypose(((65, 70, 45),) * 4, (40, 35, 30, 30)),
    "victory": _keypose(
        ((5, 5, 3), (5, 5, 3), (85, 100, 60), (85, 100, 60)), (20, 40, 35, 35), (15, -10, 0, 0)
    ),
    "spread": _keypose(((0, 0, 0),) * 4, (0, -10, 0, 0), (18, 3, -12, -18)),
    "hook": _keypose(((10, 90, 60),) * 4, (5, 0, 5, 5)),
    "lateral_pinch": _keypose(((70, 80, 45),) * 4, (5, 20, 20, 25)),
}


def sample_pose(rng: np.random.Generator) -> np.ndarray:
    """A pose from the prior: key-pose blends, synergy samples, correlated random poses."""
    u = rng.uniform()
    names = list(KEY_POSES)
    if u < 0.45:  # blend of two key poses plus noise
        a, b = rng.choice(len(names), size=2, replace=False)
        w = rng.uniform()
        pose = w * KEY_POSES[names[a]] + (1 - w) * KEY_POSES[names[b]]
        pose = pose + rng.normal(0.0, _D(6), N_POSE)
    elif u < 0.75:  # one flexion synergy for all fingers, per-finger deviations
        s = rng.uniform()
        pose = np.zeros(N_POSE)
        for i in range(4):
            si = np.clip(s + rng.normal(0, 0.15), 0, 1)
            pose[4 * i : 4 * i + 4] = [rng.normal(0, _D(6)), si * _D(85), si * _D(100), 0.0]
        pose[16:20] = [rng.uniform(_D(0), _D(55)), s * _D(45) + rng.normal(0, _D(8)), s * _D(40), s * _D(45)]
    else:  # random within limits, neighbouring fingers correlated
        raw = rng.uniform(POSE_LOWER, POSE_UPPER)
        pose = raw.copy()
        for i in range(1, 4):
            pose[4 * i + 1 : 4 * i + 3] = (
                0.6 * pose[4 * (i - 1) + 1 : 4 * (i - 1) + 3] + 0.4 * raw[4 * i + 1 : 4 * i + 3]
            )
    for i in range(4):  # DIP follows PIP (~2/3) with noise
        pose[4 * i + 3] = (2.0 / 3.0) * pose[4 * i + 2] + rng.normal(0, _D(7))
    return np.clip(pose, POSE_LOWER, POSE_UPPER)


# ---- geometry for rendering: (name, kind, keypoint a, keypoint b) ----
SEGMENTS = tuple([(f"{f}_{k}", f, CHAINS[f][k], CHAINS[f][k + 1]) for f in FINGERS for k in range(3)])


def capsules(shape: HandShape, kp: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Capsules (end a, end b, radius) of the phalanges, thumb metacarpal and forearm stub."""
    out = []
    for _name, f, a, b in SEGMENTS:
        taper = {0: 1.0, 1: 0.9, 2: 0.8}[[s[2] for s in SEGMENTS if s[1] == f].index(a)]
        r = shape.radius[f] * taper * (1.15 if f == "thumb" and a == 1 else 1.0)
        out.append((kp[a], kp[b], r))
    wrist = kp[0]
    axis = _palm_frame(kp)[:, 2]
    out.append((wrist - 0.02 * axis, wrist - 0.09 * axis, shape.forearm_radius))
    return out


def _palm_frame(kp: np.ndarray) -> np.ndarray:
    z = 0.5 * ((kp[3] - kp[0]) + (kp[4] - kp[0]))
    z /= np.linalg.norm(z)
    x = kp[2] - kp[5]
    x -= x.dot(z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def palm_box(shape: HandShape, kp: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The palm as a box: (centre, rotation, half sizes)."""
    R = _palm_frame(kp)
    mcps = kp[2:6]
    top = mcps.mean(axis=0)
    centre = 0.5 * (kp[0] + top) + R[:, 0] * 0.0
    half_len = 0.5 * np.linalg.norm(top - kp[0]) + 0.004
    half = np.array([0.5 * shape.palm_width, 0.5 * shape.palm_thickness, half_len])
    return centre, R, half


def validate_keypoints(kp: np.ndarray) -> np.ndarray:
    """Validate (21, 3) finite keypoints; returns them as float."""
    kp = np.asarray(kp, dtype=float)
    if kp.shape != (N_KEYPOINTS, 3):
        raise InvalidStateError(f"keypoints must have shape ({N_KEYPOINTS}, 3), got {kp.shape}")
    if not np.all(np.isfinite(kp)):
        raise InvalidStateError("keypoints have non-finite entries")
    return kp


def check_shape_param(value: float, lo: float, hi: float, name: str) -> float:
    """Raise InvalidParameterError unless ``lo <= value <= hi``."""
    if not lo <= value <= hi:
        raise InvalidParameterError(f"{name} must be in [{lo}, {hi}], got {value}")
    return value
