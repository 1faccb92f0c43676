"""Human keypoints -> Shadow joint angles (TeachNet's mapping criterion), torch-free.

Use it on its own as a target source when you have keypoints instead of images::

    rt = Retargeter(HandModel.shadow_hand())
    res = rt.retarget(keypoints_21x3)      # BigHand order, any frame, metres
    q24 = res.q                            # HandModel order, wrist joints 0

Criterion (after TeachNet's bio_ik set-up):

1. the keypoints are expressed in a wrist frame built from them (z = mean of wrist->MMCP
   and wrist->RMCP, y = (wrist->RMCP) x (wrist->MMCP), x = y x z) and mapped onto the
   same frame built from the Shadow's own keypoints;
2. every finger segment (MCP->PIP, PIP->DIP, DIP->TIP) keeps its human direction and is
   rescaled to the Shadow's length, chained from the Shadow's own knuckle (thumb: the
   thumb base). The original rescales the wrist->MCP vectors instead; with our human
   model's palm proportions that put the thumb base ~3 cm off the Shadow's, leaving the
   thumb goals unreachable (3 cm tip residual), so this implementation anchors at the
   knuckles, which are fixed in the Shadow's palm;
3. damped least squares over the 22 finger joints (wrist held at 0) on: fingertips
   (weight 1.0), middle-link origins / the PIP keypoints (0.2), directions of the
   proximal links and of the thumb middle link (0.1), inside the HandModel joint limits;
4. if the result self-collides (MuJoCo contacts between hand geoms), a clearance penalty
   10 max(0, 0.03 m - d)^2 on the distance between the origins of each colliding pair of
   links is added and the problem re-solved; a result that still collides is flagged
   ``collides=True`` (the dataset drops it).

Joint convention: all 22 joints incl. J1 and J2 are solved independently (the Shadow's
J0 = J1 + J2 tendon can be commanded from their sum).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.hand_model import HandModel
from compliant_hand.vision import TEACHNET_JOINTS
from compliant_hand.vision.human_hand import CHAINS, validate_keypoints

W_TIP, W_MIDDLE, W_DIR = 1.0, 0.2, 0.1
CLEARANCE, W_CLEAR = 0.03, 10.0

# Shadow link for each keypoint (BigHand order); the wrist is rh_wrist's origin
_SHADOW_FRAMES = {
    "thumb": ("rh_thproximal", "rh_thmiddle", "rh_thdistal", "rh_thtip"),
    "index": ("rh_ffproximal", "rh_ffmiddle", "rh_ffdistal", "rh_fftip"),
    "middle": ("rh_mfproximal", "rh_mfmiddle", "rh_mfdistal", "rh_mftip"),
    "ring": ("rh_rfproximal", "rh_rfmiddle", "rh_rfdistal", "rh_rftip"),
    "pinky": ("rh_lfproximal", "rh_lfmiddle", "rh_lfdistal", "rh_lftip"),
}


def wrist_frame(kp: np.ndarray) -> np.ndarray:
    """Rotation (3x3, columns x y z) of TeachNet's wrist frame from 21 keypoints."""
    a, b = kp[3] - kp[0], kp[4] - kp[0]
    z = a + b
    z /= np.linalg.norm(z)
    y = np.cross(b, a)
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return np.column_stack([x, y, z])


@dataclass
class RetargetResult:
    """One retargeted frame."""

    q: np.ndarray  # (24,) HandModel order, wrist 0
    q22: np.ndarray  # (22,) TEACHNET_JOINTS order
    cost: float  # weighted squared residual at the solution
    tip_error: float  # mean fingertip distance to the rescaled goals [m]
    collides: bool
    iterations: int


class Retargeter:
    """Keypoints -> Shadow joint angles; see the module docstring for the criterion.

    Args:
        hand: the Shadow HandModel (joint names with ``rh_`` prefix).
        collision_model: optional ``mujoco.MjModel`` of the hand (e.g.
            ``build_hand_spec(hand).compile()``) for the self-collision check; without it
            no collision check is made.
        iterations: damped least-squares iterations per solve.
    """

    def __init__(self, hand: HandModel | None = None, collision_model=None, iterations: int = 60):
        self.hand = hand if hand is not None else HandModel.shadow_hand()
        self.model = self.hand.model
        self.data = self.model.createData()
        self.iterations = int(iterations)
        if self.iterations < 1:
            raise InvalidParameterError(f"iterations must be >= 1, got {iterations}")
        names = list(self.hand.joint_names)
        self.active = np.array([names.index(n) for n in TEACHNET_JOINTS])
        self.wrist_idx = np.array([i for i, n in enumerate(names) if "WRJ" in n])
        self.lower = np.asarray(self.hand.lower)[self.active]
        self.upper = np.asarray(self.hand.upper)[self.active]
        fid = self.model.getFrameId
        self.fid_wrist = fid("rh_wrist")
        self.fids = {f: [fid(n) for n in names_] for f, names_ in _SHADOW_FRAMES.items()}
        ids: Sequence[int]
        for f, ids in self.fids.items():
            for n, i in zip(_SHADOW_FRAMES[f], ids, strict=False):
                if i >= self.model.nframes:
                    raise InvalidParameterError(f"hand model has no frame {n!r}")
        kp0 = self.shadow_keypoints(np.zeros(self.hand.nq))
        self.kp0 = kp0
        self.R_s = wrist_frame(kp0)
        self.w_s = kp0[0].copy()
        # Shadow segment lengths along each chain: wrist->MCP, MCP->PIP, PIP->DIP, DIP->TIP
        self.lengths = {}
        for f, ids in CHAINS.items():
            pts = [kp0[0]] + [kp0[i] for i in ids]
            self.lengths[f] = [float(np.linalg.norm(pts[k + 1] - pts[k])) for k in range(4)]
        self.mj_model = collision_model
        if collision_model is not None:
            import mujoco

            self._mj = mujoco
            self.mj_data = mujoco.MjData(collision_model)
            from compliant_hand.sim import JointMap

            self.qpos_index = JointMap(self.hand.joint_names, collision_model).qpos_index
            self._body_frame = {}
            for b in range(collision_model.nbody):
                name = collision_model.body(b).name
                if name and self.model.existFrame(name):
                    self._body_frame[b] = self.model.getFrameId(name)

    # ---- forward side ----
    def full_q(self, q22: np.ndarray) -> np.ndarray:
        """The (nq,) HandModel configuration with these 22 finger joints and the wrist at 0."""
        q = np.zeros(self.hand.nq)
        q[self.active] = q22
        return q

    def shadow_keypoints(self, q: np.ndarray) -> np.ndarray:
        """The Shadow's own 21 keypoints (world frame) at configuration q (24,)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        kp = np.zeros((21, 3))
        kp[0] = self.data.oMf[self.fid_wrist].translation
        for f, ids in CHAINS.items():
            for k, i in zip(ids, self.fids[f], strict=False):
                kp[k] = self.data.oMf[i].translation
        return kp

    def goals(self, kp: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
        """Human keypoints mapped into the Shadow's world frame and rescaled (21, 3).

        Each chain is anchored at the Shadow's knuckle at ``q`` (default: zero pose; only
        the little finger's knuckle depends on q, through LFJ5).
        """
        kp = validate_keypoints(kp)
        R_h = wrist_frame(kp)
        if not np.all(np.isfinite(R_h)):
            from compliant_hand.exceptions import InvalidStateError

            raise InvalidStateError("keypoints are degenerate (wrist frame undefined)")
        local = (kp - kp[0]) @ R_h  # rows in the human wrist frame
        mapped = local @ self.R_s.T  # same coordinates in the Shadow's wrist frame
        kq = self.kp0 if q is None else self.shadow_keypoints(q)
        out = np.zeros((21, 3))
        out[0] = self.w_s
        for f, ids in CHAINS.items():
            # anchor: the Shadow's own knuckle (MCP / thumb base), which is fixed in the palm
            # (little finger: moved by LFJ5, hence q); the chain above keeps the human directions
            out[ids[0]] = kq[ids[0]]
            prev_h, prev_r = mapped[ids[0]], out[ids[0]]
            for k, i in enumerate(ids[1:], start=1):
                seg = mapped[i] - prev_h
                n = np.linalg.norm(seg)
                out[i] = prev_r + (seg / n if n > 1e-9 else seg) * self.lengths[f][k]
                prev_h, prev_r = mapped[i], out[i]
        return out

    # ---- solve ----
    def _residual(self, q22: np.ndarray, g: np.ndarray, pairs) -> tuple[np.ndarray, np.ndarray]:
        q = self.full_q(q22)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        res, jac = [], []
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        cache = {}

        def P(i):
            if i not in cache:
                J = pin.getFrameJacobian(self.model, self.data, i, frame)[:3][:, self.active]
                cache[i] = (self.data.oMf[i].translation.copy(), J)
            return cache[i]

        sw_t, sw_m, sw_d = np.sqrt(W_TIP), np.sqrt(W_MIDDLE), np.sqrt(W_DIR)
        for f, ids in CHAINS.items():
            prox, mid, dist, tip = self.fids[f]
            # positions relative to the knuckle, so the anchor follows LFJ5 exactly
            pk, Jk = P(prox)
            shift = pk - g[ids[0]]
            p, J = P(tip)
            res.append(sw_t * (p - g[ids[3]] - shift))
            jac.append(sw_t * (J - Jk))
            p, J = P(mid)
            res.append(sw_m * (p - g[ids[1]] - shift))
            jac.append(sw_m * (J - Jk))
            # direction of the proximal link (thumb: also the middle link)
            dirs = [(prox, mid, ids[0], ids[1], self.lengths[f][1])]
            if f == "thumb":
                dirs.append((mid, dist, ids[1], ids[2], self.lengths[f][2]))
            for a, b, ka, kb, L in dirs:
                (pa, Ja), (pb, Jb) = P(a), P(b)
                want = g[kb] - g[ka]
                want = want / np.linalg.norm(want)
                res.append(sw_d * ((pb - pa) / L - want))
                jac.append(sw_d * (Jb - Ja) / L)
        for a, b in pairs:
            (pa, Ja), (pb, Jb) = P(a), P(b)
            d = pb - pa
            n = np.linalg.norm(d)
            if n < CLEARANCE:
                s = np.sqrt(W_CLEAR)
                res.append(np.array([s * (CLEARANCE - n)]))
                jac.append((-s * (d / max(n, 1e-9)) @ (Jb - Ja))[None, :])
        return np.concatenate(res), np.vstack(jac)

    def _solve(self, q22: np.ndarray, g: np.ndarray, pairs=()) -> tuple[np.ndarray, float, int]:
        lam = 1e-3
        r, J = self._residual(q22, g, pairs)
        cost = float(r @ r)
        it = 0
        for it in range(1, self.iterations + 1):  # noqa: B007 (returned)
            H = J.T @ J
            step = np.linalg.solve(H + lam * (np.diag(np.diag(H)) + 1e-6 * np.eye(len(q22))), -J.T @ r)
            cand = np.clip(q22 + step, self.lower, self.upper)
            r2, J2 = self._residual(cand, g, pairs)
            c2 = float(r2 @ r2)
            if c2 < cost:
                improved = cost - c2
                q22, r, J, cost = cand, r2, J2, c2
                lam = max(lam * 0.3, 1e-7)
                if improved < 1e-12:
                    break
            else:
                lam *= 10.0
                if lam > 1e6:
                    break
        return q22, cost, it

    def colliding_pairs(self, q: np.ndarray) -> list[tuple[int, int]]:
        """Pinocchio frame-id pairs of links in contact (needs ``collision_model``)."""
        if self.mj_model is None:
            return []
        mj, m, d = self._mj, self.mj_model, self.mj_data
        d.qpos[:] = 0
        d.qpos[self.qpos_index] = q
        mj.mj_kinematics(m, d)
        mj.mj_collision(m, d)
        pairs = set()
        for c in d.contact[: d.ncon]:
            if c.dist < -1e-4:
                ba, bb = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
                na, nb = m.body(ba).name, m.body(bb).name
                if {na, nb} & {"rh_palm", "rh_lfmetacarpal"} and ("proximal" in na + nb):
                    continue  # proximal phalanx on the palm edge: a contact, not a self-collision
                if ba in self._body_frame and bb in self._body_frame:
                    pairs.add((self._body_frame[ba], self._body_frame[bb]))
        return sorted(pairs)

    def retarget(self, kp: np.ndarray, q_init: np.ndarray | None = None) -> RetargetResult:
        """Solve for one frame of 21 keypoints (BigHand order, metres, any frame)."""
        g = self.goals(kp)
        starts = []
        if q_init is not None:
            starts.append(np.clip(np.asarray(q_init, float)[self.active], self.lower, self.upper))
        starts.append(np.clip(np.full(22, 0.3), self.lower, self.upper))
        starts.append(0.35 * self.lower + 0.65 * self.upper)
        best: tuple[np.ndarray, float, int] | None = None
        for s in starts:
            sol = self._solve(s.copy(), g)
            if best is None or sol[1] < best[1]:
                best = sol
            if best[1] < 1e-10:  # exact fit: no restart needed
                break
        assert best is not None  # starts is never empty
        q22, cost, iters = best
        q = self.full_q(q22)
        collides = False
        pairs = self.colliding_pairs(q)
        if pairs:
            q22, cost, more = self._solve(q22, g, pairs)
            iters += more
            q = self.full_q(q22)
            collides = bool(self.colliding_pairs(q))
        kp_s = self.shadow_keypoints(q)
        tips = [ids[3] for ids in CHAINS.values()]
        mcps = [ids[0] for ids in CHAINS.values()]
        rel = (kp_s[tips] - kp_s[mcps]) - (g[tips] - g[mcps])  # relative to the knuckles (LFJ5 moves one)
        tip_err = float(np.mean(np.linalg.norm(rel, axis=1)))
        return RetargetResult(
            q=q, q22=q22.copy(), cost=cost, tip_error=tip_err, collides=collides, iterations=iters
        )


def retarget(keypoints: np.ndarray, hand: HandModel | None = None) -> np.ndarray:
    """Convenience: 21 keypoints -> q (24,) in HandModel order (no collision check)."""
    return Retargeter(hand).retarget(keypoints).q
