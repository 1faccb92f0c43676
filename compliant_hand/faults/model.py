"""Model mismatch: the controller's Pinocchio model differs from the MuJoCo plant.

:func:`scaled_inertia_hand` (every link's mass and rotational inertia scaled by
``1 ± scale``, the sign drawn per link from a seed), :func:`no_armature_hand` (rotor
inertia missing from the model), :func:`unmodelled_friction` (a context manager that gives
the plant's hand dofs a Coulomb ``frictionloss`` the model does not have, and restores the
plant afterwards). :func:`copy_hand` and :func:`inertia_scales` are the pieces they are
built from.

These are not episode hooks: the first two build the hand a controller is given, the third
changes the plant for the duration of a ``with`` block.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence

import numpy as np
import pinocchio as pin

from compliant_hand.faults._common import check as _check
from compliant_hand.hand_model import HandModel


def copy_hand(hand: HandModel, model: pin.Model | None = None, name: str | None = None) -> HandModel:
    """A :class:`HandModel` on a copy of ``hand``'s Pinocchio model (same joints, tips, gravity)."""
    out = HandModel.from_pinocchio(
        pin.Model(hand.model if model is None else model),
        tip_frames=hand.tip_frames,
        source=hand.source,
        name=name or hand.name,
    )
    out.collision_exclude = list(hand.collision_exclude)
    out.coupled_pairs = list(hand.coupled_pairs)
    return out


def inertia_scales(hand: HandModel, scale: float, seed: int) -> np.ndarray:
    """Per-link factors ``1 ± scale``, the sign drawn per link from ``seed``.

    Indexed by Pinocchio joint/body id; entry 0 (the universe) stays 1.
    """
    _check(0 <= scale < 1, f"scale must be in [0, 1), got {scale}")
    rng = np.random.default_rng(seed)
    n = hand.model.njoints
    factors = 1.0 + scale * np.where(rng.random(n) < 0.5, -1.0, 1.0)
    factors[0] = 1.0
    return factors


def scaled_inertia_hand(hand: HandModel, scale: float, seed: int) -> HandModel:
    """The controller's model with each link's mass and rotational inertia scaled by ``1 ± scale``.

    The centre of mass of each link stays where it is; the sign of the error is drawn per
    link from ``seed``. Joints, limits, armature and gravity are unchanged, so a
    controller built on the result drives the same plant with a wrong model.
    """
    factors = inertia_scales(hand, scale, seed)
    model = pin.Model(hand.model)
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        model.inertias[i] = pin.Inertia(
            inertia.mass * factors[i], inertia.lever.copy(), inertia.inertia * factors[i]
        )
    return copy_hand(hand, model, name=f"{hand.name}_inertia_pm{round(scale * 100)}")


def no_armature_hand(hand: HandModel) -> HandModel:
    """The controller's model without rotor inertia (the plant keeps its armature)."""
    out = copy_hand(hand, name=f"{hand.name}_no_armature")
    out.set_armature(0.0)
    return out


@contextlib.contextmanager
def unmodelled_friction(sim, frictionloss: float | Sequence[float] | np.ndarray) -> Iterator[np.ndarray]:
    """Give the plant's hand dofs a Coulomb friction loss [N m] the controller's model lacks.

    Sets ``sim.model.dof_frictionloss`` for the hand's dofs (Pinocchio order, scalar or
    (nv,)) for the duration of the ``with`` block and restores the previous values after
    (also on an exception). Yields the values set.
    """
    idx = sim.joint_map.dof_index
    value = np.broadcast_to(np.asarray(frictionloss, dtype=float), (len(idx),)).copy()
    _check(
        bool(np.isfinite(value).all() and (value >= 0).all()),
        f"frictionloss must be finite and >= 0, got {value}",
    )
    saved = sim.model.dof_frictionloss.copy()
    sim.model.dof_frictionloss[idx] = value
    try:
        yield value
    finally:
        sim.model.dof_frictionloss[:] = saved
