"""numba kernels of the plant step: torque to actuator commands, the state read back.

The same results as the numpy code of :class:`~compliant_hand.sim.hand_sim.HandSim` (no
arithmetic: a coupled hand's least-squares map ``ctrl = B⁺ τ`` stays in numpy; the state's
finiteness test is the same BLAS ``qpos·qpos`` numpy computes). Imported only when
:func:`~compliant_hand.hand_model.jit.kernels_enabled`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

OK, NONFINITE, OUT_OF_RANGE = 0, 1, 2


@njit(cache=True, nogil=True)
def set_ctrl(tau, perm_ids, lo_hi, ctrl):
    """``ctrl[ids] = τ[perm]`` (one unit-gear motor per joint) if τ is finite and within ``[lo, hi]``."""
    for i in range(tau.shape[0]):
        if not math.isfinite(tau[i]):
            return NONFINITE
    perm, ids, lo, hi = perm_ids[0], perm_ids[1], lo_hi[0], lo_hi[1]
    for a in range(perm.shape[0]):
        c = tau[perm[a]]
        if c < lo[a] or c > hi[a]:
            return OUT_OF_RANGE
    for a in range(perm.shape[0]):
        ctrl[ids[a]] = tau[perm[a]]
    return OK


@njit(cache=True, nogil=True)
def read_state(qpos, qvel, index, q, v):
    """The hand's q, v from ``qpos``, ``qvel``; False if ``qpos·qpos`` or ``qvel·qvel`` is not finite."""
    if not (math.isfinite(np.dot(qpos, qpos)) and math.isfinite(np.dot(qvel, qvel))):
        return False
    for i in range(index.shape[1]):
        q[i] = qpos[index[0, i]]
        v[i] = qvel[index[1, i]]
    return True


@njit(cache=True, nogil=True)
def hand_normal_forces(geom, address, dim, efc_force, geom_info, pyramidal, acc, out):
    """ContactReadout.read: the hand contacts' normal forces (mj_contactForce's first component).

    ``geom_info`` rows, per geom: its body, whether that is a hand link, its region, an object.
    """
    n = 0
    is_hand, region, is_object = geom_info[1], geom_info[2], geom_info[3]
    for i in range(geom.shape[0]):
        g1, g2 = geom[i, 0], geom[i, 1]
        if is_hand[g1] == is_hand[g2] or address[i] < 0:
            continue
        adr = address[i]
        if pyramidal and dim[i] > 1:
            f = 0.0
            for k in range(2 * (dim[i] - 1)):
                f += efc_force[adr + k]
        else:
            f = efc_force[adr]
        out[n] = f
        n += 1
        hand, other = (g1, g2) if is_hand[g1] else (g2, g1)
        acc[0 if is_object[other] else 1, region[hand]] += f
    return n


@njit(inline="always")
def _local_force(efc_force, adr, d, mu, pyramidal):
    """mj_contactForce's first three components (normal, tangent 1, tangent 2) of one contact.

    ``mju_decodePyramid`` for a pyramidal cone (normal = the sum of the edge forces, tangent
    j = (edge 2j − edge 2j+1)·μ_j), the elliptic rows as they are, the normal alone for a
    frictionless contact.
    """
    f0 = f1 = f2 = 0.0
    if not pyramidal:
        f0 = efc_force[adr]
        if d > 1:
            f1, f2 = efc_force[adr + 1], efc_force[adr + 2]
    elif d == 1:
        f0 = efc_force[adr]
    else:
        for k in range(2 * (d - 1)):
            f0 += efc_force[adr + k]
        f1 = (efc_force[adr] - efc_force[adr + 1]) * mu[0]
        f2 = (efc_force[adr + 2] - efc_force[adr + 3]) * mu[1]
    return f0, f1, f2


@njit(cache=True, nogil=True)
def hand_contact_records(
    geom, address, dim, friction, efc_force, geom_body, is_hand, pyramidal, idx, ints, first, local
):
    """ContactReadout.records: the hand contacts and mj_contactForce's first three components.

    Per hand contact: its index, (hand body, other body, hand geom, other geom), whether the
    hand is geom1, and (normal, tangent 1, tangent 2) as ``mju_decodePyramid`` (or the copy of
    the elliptic rows) computes them.
    """
    n = 0
    for i in range(geom.shape[0]):
        g1, g2 = geom[i, 0], geom[i, 1]
        b1, b2 = geom_body[g1], geom_body[g2]
        if is_hand[b1] == is_hand[b2] or address[i] < 0:
            continue
        f0, f1, f2 = _local_force(efc_force, address[i], dim[i], friction[i], pyramidal)
        idx[n], first[n] = i, is_hand[b1]
        local[n, 0], local[n, 1], local[n, 2] = f0, f1, f2
        if is_hand[b1]:
            ints[n, 0], ints[n, 1], ints[n, 2], ints[n, 3] = b1, b2, g1, g2
        else:
            ints[n, 0], ints[n, 1], ints[n, 2], ints[n, 3] = b2, b1, g2, g1
        n += 1
    return n


@njit(cache=True, nogil=True)
def hand_contact_arrays(geom, address, dim, friction, frame, pos, efc_force, geom_info, pyramidal, ints,
                        position, normal, force, normal_force):  # fmt: skip
    """ContactReadout.arrays: the hand contacts' ids, world position, normal and force on the other body.

    The local force is what :func:`hand_contact_records` decodes (mj_contactForce's normal and
    tangents); ``force = Σ_j frame_j · local_j`` (the contact frame's rows), then signed so it
    acts on the other body, as the numpy reference's ``einsum`` computes it.
    """
    n = 0
    body, is_hand = geom_info[0], geom_info[1]
    for i in range(geom.shape[0]):
        g1, g2 = geom[i, 0], geom[i, 1]
        if is_hand[g1] == is_hand[g2] or address[i] < 0:
            continue
        f0, f1, f2 = _local_force(efc_force, address[i], dim[i], friction[i], pyramidal)
        sign = 1.0 if is_hand[g1] else -1.0
        hg, og = (g1, g2) if is_hand[g1] else (g2, g1)
        ints[n, 0], ints[n, 1], ints[n, 2], ints[n, 3] = body[hg], body[og], hg, og
        for c in range(3):
            position[n, c] = pos[i, c]
            normal[n, c] = frame[i, c] * sign
            w = 0.0  # einsum's sum starts at +0 (so a zero force has einsum's sign)
            w += frame[i, c] * f0
            w += frame[i, 3 + c] * f1
            w += frame[i, 6 + c] * f2
            force[n, c] = w * sign
        normal_force[n] = f0
        n += 1
    return n
