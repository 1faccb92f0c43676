"""HandModel: the one place Pinocchio lives.

A :class:`HandModel` wraps a fixed-base ``pinocchio.Model`` of a hand whose joints are all
one-DoF (revolute or prismatic, ``nq == nv``). :meth:`HandModel.update` runs the dynamics
algorithms for one state; afterwards :meth:`mass_matrix`, :meth:`gravity`,
:meth:`nonlinear_effects`, :meth:`coriolis` and :meth:`fingertip_positions` are cheap
reads (the last three are computed on first use and cached until the next update), and
:meth:`HandModel.inertial_torque` forms ``M a + C(q, v) w`` from two RNEA passes.

The module is one idea, the class that owns a hand's Pinocchio ``Data`` (and its hot
path written out inline), hence its length.

Joint order is Pinocchio's order (the URDF's depth-first order, MuJoCo's order for
:meth:`HandModel.from_mujoco`); every other module (controllers, MuJoCo plant, TeachNet)
maps to it by joint name. The loaders (URDF, MJCF, compiled MuJoCo models, Pinocchio, the
two shipped hands) record the hand's :class:`~compliant_hand.hand_model.description.Description`,
from which the MuJoCo plant builds the same robot.

Example:
    >>> hand = HandModel.shadow_hand()
    >>> hand.update(hand.neutral(), np.zeros(hand.nv))
    >>> M = hand.mass_matrix()        # (nv, nv) [kg m^2]
    >>> g = hand.gravity()            # (nv,) [N m]
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt
import pinocchio as pin

from compliant_hand import assets
from compliant_hand.exceptions import InvalidStateError, ModelLoadError, UnknownNameError
from compliant_hand.hand_model.description import (
    Description,
    default_package_dirs,
)
from compliant_hand.hand_model.jit import compiled_entry, load_kernels
from compliant_hand.hand_model.joint_data import JointData
from compliant_hand.hand_model.loaders import describe, load_mujoco, load_urdf
from compliant_hand.hand_model.validation import check_state, check_vector

STANDARD_GRAVITY = 9.81  # [m/s^2]
_NLE, _CORIOLIS, _FK = 1, 2, 4  # HandModel._lazy bits
_ND, _F64, _frombuffer, _isfinite = np.ndarray, np.dtype(np.float64), np.frombuffer, math.isfinite
# np.vdot: the BLAS dot of ndarray.dot, but numpy does not test the floating-point flags
# after it, so inf·0 in a finiteness test raises no "invalid value" warning (nor
# FloatingPointError under np.errstate(all="raise")); tests/test_model_terms_speed.py checks.
_vdot = np.vdot
_crba, _gravity, _rnea = pin.crba, pin.computeGeneralizedGravity, pin.rnea

__all__ = ["STANDARD_GRAVITY", "HandModel", "check_vector"]


class HandModel(JointData):
    """Dynamics of a fixed-base hand through Pinocchio.

    Args:
        model: a Pinocchio model with ``nq == nv`` (one-DoF joints only). It is copied
            unless ``copy_model=False`` (then the caller must not change it afterwards).
        tip_frames: names of the fingertip frames, in the order
            :meth:`fingertip_positions` returns them. ``None`` takes every frame whose name
            ends in ``"tip"``, in model order.
        source: where the model came from (a file path, or ``"pinocchio.Model"``), for
            display; a ``.urdf`` path also serves as the description when none is given.
        name: display name.
        description: what the MuJoCo plant builds the hand from
            (:class:`~compliant_hand.hand_model.description.Description`); the loaders set it.

    Attributes:
        model: the wrapped ``pinocchio.Model``.
        data: its ``pinocchio.Data`` (results of the last :meth:`update`).
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        tip_frames: Sequence[str] | None = None,
        source: str | Path = "pinocchio.Model",
        name: str | None = None,
        copy_model: bool = True,
        description: Description | None = None,
    ):
        if not isinstance(model, pin.Model):
            raise ModelLoadError(f"HandModel needs a pinocchio.Model, got {type(model).__name__}")
        multi = [
            f"{model.names[j]} ({model.joints[j].shortname()})"
            for j in range(1, model.njoints)
            if model.joints[j].nq != 1 or model.joints[j].nv != 1
        ]
        if model.nq != model.nv or multi:
            raise ModelLoadError(
                f"HandModel supports one-DoF joints only (nq == nv); model {model.name!r} has "
                f"nq={model.nq}, nv={model.nv}: free-flyer, ball or continuous joints {multi}"
            )
        if model.nv == 0:
            raise ModelLoadError(f"model {model.name!r} has no joints")
        self.model = pin.Model(model) if copy_model else model
        self.data = self.model.createData()
        self.source = str(source)
        self.name = name or self.model.name
        self.joint_names: tuple[str, ...] = tuple(self.model.names[i] for i in range(1, self.model.njoints))
        self._joint_index = {n: i for i, n in enumerate(self.joint_names)}
        frame_names = [f.name for f in self.model.frames]
        if tip_frames is None:
            tip_frames = [
                f.name for f in self.model.frames if f.type == pin.FrameType.BODY and f.name.endswith("tip")
            ]
        for tip in tip_frames:
            if not self.model.existFrame(tip):
                raise UnknownNameError("fingertip frame", tip, frame_names)
        self.tip_frames: tuple[str, ...] = tuple(tip_frames)
        self._tip_ids = [self.model.getFrameId(t) for t in self.tip_frames]
        nv = self.model.nv
        self._q = np.zeros(nv)
        self._v = np.zeros(nv)
        self._q.setflags(write=False)
        self._v.setflags(write=False)
        self._lower_tri = np.tril_indices(nv, -1)
        # Pinocchio 3 fills only the upper triangle of M in crba; newer releases fill both,
        # by a copy (M == M.T bit for bit, which lets mass_matrix() hand out crba's own
        # copy). Tested exactly, also at a configuration where M is dense.
        self._symmetrize = False
        for q in (self.neutral(), np.sin(np.arange(1.0, nv + 1.0))):
            M = pin.crba(self.model, self.data, q)
            self._symmetrize |= not np.array_equal(M, M.T)
        # Description facts the MuJoCo plant reads (set by the loaders; users may edit them):
        self.collision_exclude: list[tuple[str, str]] = []  # link pairs never in contact
        self.coupled_pairs: list[tuple[str, str, str]] = []  # (J1, J2, tendon name) of J0 couplings
        self.balanced_links: list[str] = []  # links whose inertia was balanced on load
        if description is None and self.source.endswith(".urdf") and Path(self.source).is_file():
            description = Description("urdf", Path(self.source), default_package_dirs(Path(self.source)))
        self.description: Description | None = description
        self._updated = False
        self._lazy = 0  # bits: _NLE, _CORIOLIS, _FK computed at the current state
        self._nv, self._shape = nv, (nv,)
        self._zero_v = np.zeros(nv)
        self._zero_v.setflags(write=False)
        self._ref_data: pin.Data | None = None  # inertial_torque's own Data (made on first use)
        self._all_finite = self._first_finite_test  # update's finiteness test: bound at the first update
        self._bind_data()

    def _first_finite_test(self, q: np.ndarray, v: np.ndarray) -> bool:
        """The first update's finiteness test: binds the compiled one, then runs it.

        Bound at the first update, not at construction: a model built only to be read
        (kinematics, limits, descriptions) does not import numba. Afterwards
        ``_all_finite`` is the compiled test, or None without numba (``np.vdot``).
        """
        kern = load_kernels("compliant_hand.hand_model.kernels")
        ro = _frombuffer(self._zero_v.tobytes())  # update's copies: read-only float64 vectors
        finite = self._all_finite = None if kern is None else compiled_entry(kern.all_finite, ro, ro)
        return finite(q, v) if finite is not None else _isfinite(_vdot(q, v))

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["_all_finite"]  # a compiled entry point does not pickle: bound again after loading
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._all_finite = self._first_finite_test

    def _bind_data(self) -> None:
        """Cache views of data.M, data.g, data.C (each ``data.M`` builds a new array).

        Pinocchio fills them in place; a replaced ``self.data`` is noticed and re-read.
        ``_Mc``/``_gc`` hold the fresh copies of M and g that ``pin.crba`` and
        ``pin.computeGeneralizedGravity`` return, unshared until the first
        ``mass_matrix()``/``gravity()`` hands them out (then ``None``: later calls copy).
        """
        self._bound = self.data
        self._Mv, self._gv, self._Cv = self.data.M, self.data.g, self.data.C
        self._Mc = self._gc = None

    # ------------------------------------------------------------------ loaders
    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        *,
        armature: float | npt.ArrayLike | None = None,
        tip_frames: Sequence[str] | None = None,
        gravity: npt.ArrayLike | None = None,
        balance_inertia: bool = False,
        package_dirs: Sequence[str | Path] = (),
        name: str | None = None,
    ) -> HandModel:
        """Build from a URDF file.

        Args:
            path: URDF file.
            armature: rotor inertia added to each joint [kg m^2] (scalar or (nv,)); URDF
                cannot store it. MuJoCo adds the same armature to its M(q).
            tip_frames: fingertip frame names (default: frames ending in ``"tip"``).
            gravity: gravity vector in the base frame [m/s^2] (default (0, 0, -9.81)).
            balance_inertia: apply :func:`balance_urdf_inertias` first (warns when a link
                changes), for descriptions MuJoCo would otherwise reject.
            package_dirs: folders holding the packages of ``package://`` mesh paths, as
                Pinocchio's ``package_dirs`` (``ROS_PACKAGE_PATH`` and the URDF's own
                ancestor folders are searched too); the MuJoCo plant loads the collision
                meshes (STL, OBJ) from there.
            name: display name.
        """
        return load_urdf(cls, Path(path), armature, tip_frames, gravity, balance_inertia, package_dirs, name)

    @classmethod
    def from_mjcf(
        cls,
        path: str | Path,
        *,
        tip_frames: Sequence[str] | None = None,
        root: str | None = None,
        effort_limit: float | npt.ArrayLike | Mapping[str, float] | None = None,
        name: str | None = None,
    ) -> HandModel:
        """Build from an MJCF file: MuJoCo compiles it, then :meth:`from_mujoco` reads the result.

        Includes, defaults, meshes and inertias from geoms are read exactly as MuJoCo reads
        them; the plant (``HandSim(hand)``) is built from the same file. Arguments as for
        :meth:`from_mujoco`.
        """
        return load_mujoco(
            cls, Path(path), root=root, tip_frames=tip_frames, effort_limit=effort_limit, name=name
        )

    @classmethod
    def from_mujoco(
        cls,
        model_or_path: mujoco.MjModel | str | Path,
        *,
        root: str | None = None,
        tip_frames: Sequence[str] | None = None,
        effort_limit: float | npt.ArrayLike | Mapping[str, float] | None = None,
        name: str | None = None,
    ) -> HandModel:
        """Build the Pinocchio model of a compiled MuJoCo model (or of a file MuJoCo loads).

        Bodies, hinge and slide joints (axes, anchors, ``ref``), the compiled inertias,
        armature, damping, friction loss, joint ranges, gravity and the effort limits of
        the actuators are read from MuJoCo (:mod:`~compliant_hand.hand_model.mujoco_import`),
        so M(q) and C(q, q̇) q̇ + g(q) equal MuJoCo's. Joints are in MuJoCo's order.

        Args:
            model_or_path: a ``mujoco.MjModel`` (copied; ``HandSim(hand)`` simulates that
                copy) or an MJCF/URDF file.
            root: the body whose subtree is the hand (default: every body); needed when
                the model holds other bodies with free or ball joints (task objects).
            tip_frames: fingertip frames (default: body frames ending in ``"tip"``, else
                site frames ending in ``"tip"``).
            effort_limit: overrides the actuators' limits [N m]: a number, an (nv,)
                array, or ``{joint name: limit}`` for some joints. Joints left without a
                limit are named in a warning.
            name: display name.

        Raises:
            ModelLoadError: ball or free joints in the subtree (named), no joints, a file
                MuJoCo cannot compile.
        """
        return load_mujoco(
            cls, model_or_path, root=root, tip_frames=tip_frames, effort_limit=effort_limit, name=name
        )

    @classmethod
    def from_pinocchio(cls, model: pin.Model, *, tip_frames: Sequence[str] | None = None, **kw) -> HandModel:
        """Wrap a Pinocchio model you already have (it is copied).

        It carries no robot description, so ``HandSim(hand)`` cannot build its plant: pass
        ``description=`` (or a ``.urdf`` ``source=``), or give ``HandSim`` a compiled
        ``mujoco.MjModel``, or load the hand with :meth:`from_urdf` / :meth:`from_mjcf` /
        :meth:`from_mujoco` instead.
        """
        return cls(model, tip_frames=tip_frames, **kw)

    @classmethod
    def shadow_hand(cls, *, gravity: npt.ArrayLike | None = None) -> HandModel:
        """The project's right Shadow Hand E (24 DoF), with the armature of ``shadow_hand_params.json``."""
        params = json.loads(assets.shadow_hand_params().read_text())
        hand = cls.from_urdf(
            assets.shadow_hand_urdf(),
            armature=float(params["armature"]),
            tip_frames=[f["name"] for f in params["tip_frames"]],
            gravity=gravity,
            name="shadow_hand_right",
        )
        hand.collision_exclude = [(a, b) for a, b in params["collision_exclude"]]
        hand.coupled_pairs = [(f"rh_{f}J1", f"rh_{f}J2", f"rh_{f}J0") for f in ("FF", "MF", "RF", "LF")]
        return hand

    @classmethod
    def allegro_hand(cls, side: str = "right", *, gravity: npt.ArrayLike | None = None) -> HandModel:
        """example-robot-data's Allegro hand (16 DoF), inertias balanced as MuJoCo requires."""
        hand = cls.from_urdf(
            assets.allegro_hand_urdf(side),
            balance_inertia=True,
            gravity=gravity,
            name=f"allegro_hand_{side}",
        )
        # The palm box overlaps the thumb's second link at rest; MuJoCo filters only
        # parent-child pairs, and link_13.0 is the palm's grandchild.
        hand.collision_exclude = [("palm_link", "link_13.0")]
        return hand

    # ------------------------------------------------------------------ properties
    @property
    def q(self) -> np.ndarray:
        """Configuration of the last update (read-only copy) [rad]."""
        return self._q

    @property
    def v(self) -> np.ndarray:
        """Velocity of the last update (read-only copy) [rad/s]."""
        return self._v

    def joint_index(self, name: str) -> int:
        """Index of a joint in Pinocchio order."""
        try:
            return self._joint_index[name]
        except KeyError:
            raise UnknownNameError("joint", name, self.joint_names) from None

    def neutral(self) -> np.ndarray:
        """A configuration inside the limits: 0 clipped to [lower, upper] (nv,) [rad]."""
        return np.clip(np.zeros(self.nv), self.model.lowerPositionLimit, self.model.upperPositionLimit)

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """Uniform random configuration within the joint limits (nv,) [rad]."""
        return rng.uniform(self.model.lowerPositionLimit, self.model.upperPositionLimit)

    def set_armature(self, armature: float | npt.ArrayLike) -> None:
        """Set the rotor inertia of every joint [kg m^2] (scalar or (nv,))."""
        arm = np.broadcast_to(np.asarray(armature, dtype=float), (self.nv,)).copy()
        if not np.isfinite(arm).all() or (arm < 0).any():
            raise InvalidStateError(f"armature must be finite and >= 0, got {arm}")
        self.model.armature = arm
        self._updated = False

    def set_effort_limit(self, limit: float | npt.ArrayLike | Mapping[str, float]) -> None:
        """Set joint torque limits [N m]: a number, an (nv,) array, or ``{joint: limit}`` for some joints."""
        if isinstance(limit, Mapping):
            values = self.model.effortLimit.copy()
            for joint, value in limit.items():
                values[self.joint_index(joint)] = float(value)
        else:
            values = np.broadcast_to(np.asarray(limit, dtype=float), (self.nv,)).copy()
        if np.isnan(values).any() or (values <= 0).any():
            raise InvalidStateError(f"effort limits must be > 0 [N m] (inf: none), got {values.tolist()}")
        self.model.effortLimit = values

    def set_gravity(self, gravity: npt.ArrayLike) -> None:
        """Set gravity in the base frame (3,) [m/s^2] (the hand's mounting orientation)."""
        g = check_vector(gravity, 3, "gravity")
        self.model.gravity = pin.Motion(g, np.zeros(3))
        self._updated = False

    # ------------------------------------------------------------------ algorithms
    def update(self, q: npt.ArrayLike, v: npt.ArrayLike | None = None) -> HandModel:
        """Run the dynamics for one state; return ``self``.

        Computes M(q) (CRBA) and g(q) now; C(q, v), nonlinear effects and forward
        kinematics on first request.

        Args:
            q: joint positions (nv,) [rad].
            v: joint velocities (nv,) [rad/s]; default zero.

        Raises:
            InvalidStateError: wrong size or non-finite entries.
        """
        shape = self._shape
        if (  # the fast path of check_state, inlined (the hot loop calls this every step)
            type(q) is _ND
            and type(v) is _ND
            and q.dtype is _F64
            and v.dtype is _F64
            and q.shape == shape
            and v.shape == shape
        ):
            # Immutable copies (no one can make a bytes-backed array writable). q·v is
            # finite iff every entry of q and v is (x·inf, 0·inf, x·NaN are not finite and
            # no sum with such a term is); non-finite: check_state raises, an overflowing
            # q·v of finite entries passes its full checks.
            q, v = _frombuffer(q.tobytes()), _frombuffer(v.tobytes())
            finite = self._all_finite
            if not (finite(q, v) if finite is not None else _isfinite(_vdot(q, v))):
                q, v = check_state(q, v, self._nv)
        elif v is None:
            q, v = check_vector(q, self._nv, "q"), self._zero_v
            q.setflags(write=False)
        else:
            q, v = check_state(q, v, self._nv)
        self._q, self._v = q, v  # the body of update_trusted, inlined
        model, data = self.model, self.data
        self._Mc = _crba(model, data, q)
        self._gc = _gravity(model, data, q)
        self._updated = True
        self._lazy = 0
        return self

    def update_trusted(self, q: np.ndarray, v: np.ndarray) -> HandModel:
        """:meth:`update` without its checks and copies, for a loop that owns its state arrays.

        ``q`` and ``v`` must be finite float64 (nv,) arrays that nobody writes while the
        model holds them: :func:`~compliant_hand.rollout.run_episode` passes the state that
        :meth:`HandSim.step <compliant_hand.sim.hand_sim.HandSim.step>` has just made and
        checked (when no hook alters what the controller senses). Anything else gives wrong
        numbers, not an error: use :meth:`update`.
        """
        self._q, self._v = q, v
        model, data = self.model, self.data
        self._Mc = _crba(model, data, q)  # Pinocchio returns a fresh copy of data.M ...
        self._gc = _gravity(model, data, q)  # ... and of data.g: the first reads hand them out
        self._updated = True
        self._lazy = 0  # nothing of nle, C, kinematics computed at this state yet
        return self

    def _require_update(self) -> None:
        if not self._updated:
            raise InvalidStateError(
                "HandModel.update(q, v) must be called first (or again after a model change)"
            )

    def mass_matrix(self, copy: bool = True) -> np.ndarray:
        """Joint-space inertia M(q) including armature (nv, nv) [kg m^2].

        Args:
            copy: return a new array (default): M(q) of the last :meth:`update`. ``False``
                returns Pinocchio's buffer, which the next :meth:`update` overwrites.
        """
        if copy and self._updated and self.data is self._bound and not self._symmetrize:
            M = self._Mc  # crba's own copy of data.M, not handed out yet
            if M is not None:
                self._Mc = None
                return M
        if not self._updated:
            self._require_update()
        if self.data is not self._bound:
            self._bind_data()
        M = self._Mv
        if self._symmetrize:
            M[self._lower_tri] = M.T[self._lower_tri]
        if copy:
            return M.copy()
        self._Mc = None  # the caller may write into the buffer: later copies are of it
        return M

    def gravity(self, copy: bool = True) -> np.ndarray:
        """Generalized gravity g(q) (nv,) [N m]: the torque that holds the hand still.

        Args:
            copy: as for :meth:`mass_matrix`.
        """
        if copy and self._updated and self.data is self._bound:
            g = self._gc  # computeGeneralizedGravity's own copy of data.g
            if g is not None:
                self._gc = None
                return g
        if not self._updated:
            self._require_update()
        if self.data is not self._bound:
            self._bind_data()
        if copy:
            return self._gv.copy()
        self._gc = None
        return self._gv

    def nonlinear_effects(self, copy: bool = True) -> np.ndarray:
        """C(q, v) v + g(q) (nv,) [N m]; MuJoCo's ``qfrc_bias``."""
        self._require_update()
        if not self._lazy & _NLE:
            pin.nonLinearEffects(self.model, self.data, self._q, self._v)
            self._lazy |= _NLE
        return self.data.nle.copy() if copy else self.data.nle

    def coriolis(self, copy: bool = True) -> np.ndarray:
        """Coriolis matrix C(q, v) with Ṁ − 2C skew-symmetric (nv, nv) [N m s/rad]."""
        self._require_update()
        if not self._lazy & _CORIOLIS:
            pin.computeCoriolisMatrix(self.model, self.data, self._q, self._v)
            self._lazy |= _CORIOLIS
        if self.data is not self._bound:
            self._bind_data()
        return self._Cv.copy() if copy else self._Cv

    def inertial_torque(self, a: npt.ArrayLike, w: npt.ArrayLike) -> np.ndarray:
        """``M(q) a + C(q, v) w`` (nv,) [N m] at the state (q, v) of the last :meth:`update`.

        With ``a = q̈_r`` [rad/s^2] and ``w = q̇_r`` [rad/s] it is the Slotine–Li reference
        torque less g(q). No Coriolis matrix is formed: Pinocchio's C is
        Christoffel-consistent (``C(q, v) w == C(q, w) v``), so the quadratic term
        ``Q(x) = C(q, x) x`` polarizes, ``C(q, v) w = Q((v + w)/2) − Q((v − w)/2)``, and::

            M a + C(q, v) w = rnea(q, (v + w)/2, a) − rnea(q, (v − w)/2, 0)    # g cancels

        Two RNEA passes, cheaper than ``computeCoriolisMatrix`` and two matrix products
        (``benchmarks/bench_model.py --breakdown`` times both), on a ``pinocchio.Data`` of
        its own: :attr:`data` (M, g) and the lazily computed terms of the update are left
        alone. Equals ``mass_matrix() @ a + coriolis() @ w`` to round-off, not bit for bit.

        Args:
            a: an acceleration (nv,) [rad/s^2].
            w: a velocity (nv,) [rad/s].

        Raises:
            InvalidStateError: no :meth:`update` yet (or a model change since), or ``a``,
                ``w`` not finite (nv,) vectors (the messages of :func:`check_vector`).
        """
        if (
            type(a) is _ND
            and type(w) is _ND
            and a.dtype is _F64
            and w.dtype is _F64
            and a.shape == self._shape
            and w.shape == self._shape
        ):
            if _isfinite(_vdot(a, w)):  # the finiteness test of update
                return self._inertial_torque(a, w)
        return self._inertial_torque(check_vector(a, self._nv, "a"), check_vector(w, self._nv, "w"))

    def _inertial_torque(self, a: np.ndarray, w: np.ndarray) -> np.ndarray:
        """:meth:`inertial_torque` trusting ``a``, ``w``: float64 (nv,) arrays (a new array)."""
        if not self._updated:
            self._require_update()
        vp = self._v + w
        vp *= 0.5  # (v + w)/2
        return self._rnea_difference(vp, vp - w, a)

    def _rnea_difference(self, vp: np.ndarray, vm: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``rnea(q, vp, a) − rnea(q, vm, 0)`` at the last update's q (a new array); trusted inputs."""
        r1, r2 = self._rnea_pair(vp, vm, a)
        r1 -= r2
        return r1

    def _rnea_pair(self, vp: np.ndarray, vm: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``rnea(q, vp, a)`` (M a + Q(vp) + g) and ``rnea(q, vm, 0)`` (Q(vm) + g): new arrays."""
        data = self._ref_data
        if data is None:
            data = self._ref_data = self.model.createData()
        model, q = self.model, self._q
        return _rnea(model, data, q, vp, a), _rnea(model, data, q, vm, self._zero_v)

    def _forward_kinematics(self) -> None:
        self._require_update()
        if not self._lazy & _FK:
            pin.framesForwardKinematics(self.model, self.data, self._q)
            self._lazy |= _FK

    def fingertip_positions(self) -> np.ndarray:
        """Fingertip frame origins in the base frame, in ``tip_frames`` order (n_tips, 3) [m]."""
        self._forward_kinematics()
        return np.array([self.data.oMf[i].translation for i in self._tip_ids]).reshape(-1, 3)

    def frame_placement(self, name: str) -> pin.SE3:
        """Placement of any frame in the base frame at the last update (a copy)."""
        if not self.model.existFrame(name):
            raise UnknownNameError("frame", name, [f.name for f in self.model.frames])
        self._forward_kinematics()
        return pin.SE3(self.data.oMf[self.model.getFrameId(name)])

    def potential_energy(self) -> float:
        """Gravitational potential energy at the last update [J] (zero at the base origin)."""
        self._require_update()
        return float(pin.computePotentialEnergy(self.model, self.data, self._q))

    def __repr__(self) -> str:
        return f"HandModel({self.name!r}, nv={self.nv}, tips={list(self.tip_frames)})"

    def describe(self) -> str:
        """A table of the joints: index, name, limits, effort, velocity, damping, friction, armature."""
        return describe(self)
