"""numba kernel of :meth:`HandModel.update <compliant_hand.hand_model.model.HandModel.update>`'s check.

Imported only when :func:`~compliant_hand.hand_model.jit.kernels_enabled`; without it the
check is ``math.isfinite(np.vdot(q, v))`` (with a full check when that overflows).
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, nogil=True)
def all_finite(q, v):
    """Whether every entry of ``q`` and ``v`` is finite: ``x·0`` is 0 for finite x, NaN otherwise."""
    s = 0.0
    for i in range(q.shape[0]):
        s += q[i] * 0.0 + v[i] * 0.0
    return s == 0.0
