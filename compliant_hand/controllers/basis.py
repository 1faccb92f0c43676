"""Phase variable and normalised Gaussian basis (seed Section III-B).

The seed encodes every compliant profile (stiffness, damping, feedforward) as an inner
product ``θᵀ g(s)`` with a normalised Gaussian basis vector ``g`` evaluated at a phase
``s`` that decays as ``ṡ = −s`` (here ``ṡ = −s/τ_s``, so a task of ``T`` seconds can
span the basis):

    s(t)   = exp(−t/τ_s),                 s(0) = 1
    ω_n(s) = exp(−½ h_n (s − c_n)²)
    [g]_n  = ω_n(s) / Σ_m ω_m(s)           (Σ_n g_n = 1, g_n ≥ 0)
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from compliant_hand.controllers import layout as L
from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.hand_model.jit import load_kernels

#: Steps of one precomputed block of :meth:`PhaseBasis.step` (0.5 s at 1 kHz).
BLOCK = L.BASIS_BLOCK


def default_centres(n_basis: int, tau_s: float, duration: float) -> np.ndarray:
    """Centres ``c_n`` spread evenly in *time* over ``[0, duration]`` seconds.

    ``c_n = exp(−t_n/τ_s)`` with ``t_n = n·duration/(N−1)``, so consecutive centres are
    visited at equal time intervals while the phase decays.

    Args:
        n_basis: number of basis functions N (≥ 1).
        tau_s: phase time constant τ_s [s].
        duration: time the centres cover [s].

    Returns:
        (N,) centres in (0, 1], decreasing.
    """
    if n_basis == 1:
        return np.ones(1)
    t = np.linspace(0.0, duration, n_basis)
    return np.exp(-t / tau_s)


def default_widths(centres: np.ndarray, overlap: float = 1.0) -> np.ndarray:
    """Widths ``h_n = (overlap / Δc_n)²`` [1/phase²], Δc_n the gap to the nearest neighbour.

    Each Gaussian's standard deviation equals ``Δc_n / overlap`` phase units, so adjacent
    functions overlap at about ``exp(−½) ≈ 0.61`` of their peak for ``overlap = 1``.
    A single basis function gets ``h = 1`` (it is constant after normalisation anyway).
    """
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        return np.ones(1)
    gaps = np.abs(np.diff(c))
    left = np.concatenate([gaps[:1], gaps])
    right = np.concatenate([gaps, gaps[-1:]])
    delta = np.minimum(left, right)
    return (overlap / delta) ** 2


class PhaseBasis:
    """The phase ``s`` and its normalised Gaussian basis ``g(s)``.

    Args:
        n_basis: number of Gaussians N (≥ 1).
        tau_s: phase time constant τ_s [s] (``ṡ = −s/τ_s``; the seed uses τ_s = 1 s).
        duration: time span the default centres cover [s]; default ``3 τ_s`` (the phase
            falls from 1 to e⁻³ ≈ 0.05 over it).
        centres: explicit centres ``c_n`` (N,) [phase units]; overrides ``duration``.
        widths: explicit widths ``h_n`` (N,) [1/phase²] or a scalar; default
            :func:`default_widths`.
        freeze: keep ``s = 1`` forever (open-ended teleoperation: the profiles are then
            constant in time and adaptation acts on one set of weights ``θᵀ g(1)``).

    The phase is integrated exactly, ``s ← s·exp(−dt/τ_s)``, so after any sequence of
    steps ``s = exp(−t/τ_s)`` up to rounding.

    While ``dt`` stays the same, :meth:`step` serves ``s``, ``t`` and ``g`` from a block of
    :data:`BLOCK` steps computed ahead with the same operations (the same numbers as one
    step at a time; a different ``dt`` starts a new block from the current phase).
    """

    def __init__(
        self,
        n_basis: int = 10,
        tau_s: float = 1.0,
        *,
        duration: float | None = None,
        centres: npt.ArrayLike | None = None,
        widths: npt.ArrayLike | float | None = None,
        freeze: bool = False,
    ):
        if int(n_basis) != n_basis or n_basis < 1:
            raise InvalidParameterError(f"n_basis must be an integer >= 1, got {n_basis!r}")
        if not (math.isfinite(tau_s) and tau_s > 0):
            raise InvalidParameterError(f"tau_s must be finite and > 0 [s], got {tau_s!r}")
        self.n_basis = int(n_basis)
        self.tau_s = float(tau_s)
        self.duration = 3.0 * self.tau_s if duration is None else float(duration)
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise InvalidParameterError(f"duration must be finite and > 0 [s], got {duration!r}")
        if centres is None:
            c = default_centres(self.n_basis, self.tau_s, self.duration)
        else:
            c = np.asarray(centres, dtype=float).reshape(-1)
            if c.shape != (self.n_basis,) or not np.isfinite(c).all():
                raise InvalidParameterError(f"centres must be {self.n_basis} finite values, got {centres!r}")
        if widths is None:
            h = default_widths(c)
        else:
            h = np.broadcast_to(np.asarray(widths, dtype=float), (self.n_basis,)).copy()
            if not (np.isfinite(h).all() and (h > 0).all()):
                raise InvalidParameterError(f"widths must be finite and > 0 [1/phase^2], got {widths!r}")
        self.centres = c
        self.widths = h
        self._neg_half_h = -0.5 * h
        self._ones = np.ones(self.n_basis)
        # the cursor (layout B_*: next step of the block, its size, frozen) and the block's dt
        self._pos, self._bdt = np.zeros(3, dtype=np.int64), np.full(1, math.nan)
        self.freeze = freeze
        self._G: np.ndarray | None = None  # a copy of the block in a controller's arena
        self._sblk: list[float] = []
        self._tblk: list[float] = []
        self._gblk = np.empty((0, self.n_basis))
        self.reset()

    def reset(self) -> None:
        """Restart the phase at ``s = 1``."""
        self._s, self._t = 1.0, 0.0  # the phase before the block's first step
        self._g = gaussian_basis(1.0, self.centres, self.widths)
        self._pos[L.B_NEXT] = self._pos[L.B_SIZE] = 0
        self._bdt[0] = math.nan  # no block
        if self._G is not None:
            self._G[0] = self._g  # at cursor 0, G[0] holds the current g (what a frozen step reads)

    def _rehome(self, pos: np.ndarray, bdt: np.ndarray, G: np.ndarray) -> None:
        """Keep the cursor, the block's dt and a copy of the block in a controller's arena (views).

        The compiled step then serves ``g`` itself (layout ``B_*``): it reads row ``next`` of
        ``G`` and advances the cursor, and asks for :meth:`_fill` (``STATUS_FILL``) at the end
        of a block or when ``dt`` changes.
        """
        pos[:], bdt[:] = self._pos, self._bdt
        self._pos, self._bdt, self._G = pos, bdt, G
        G[: len(self._gblk)] = self._gblk
        if not self._pos[L.B_NEXT]:
            G[0] = self._g  # at cursor 0, G[0] holds the current g (what a frozen step reads)

    @property
    def freeze(self) -> bool:
        """Whether the phase stays at ``s = 1`` (kept in the cursor, which compiled steps read)."""
        return bool(self._pos[L.B_FROZEN])

    @freeze.setter
    def freeze(self, value: bool) -> None:
        self._pos[L.B_FROZEN] = bool(value)

    @property
    def s(self) -> float:
        """Current phase (dimensionless, 1 at reset)."""
        k = self._pos[0]
        return self._sblk[k - 1] if k else self._s

    @property
    def t(self) -> float:
        """Time integrated since the reset [s]."""
        k = self._pos[0]
        return self._tblk[k - 1] if k else self._t

    @property
    def g(self) -> np.ndarray:
        """Basis vector at the current phase (N,) (read-only while it comes from a block)."""
        k = self._pos[0]
        return self._gblk[k - 1] if k else self._g

    def step(self, dt: float) -> np.ndarray:
        """Advance the phase by ``dt`` [s] and return ``g(s)`` at the new phase (N,)."""
        if self.freeze:
            return self.g
        pos = self._pos
        k = pos[0]
        if k == pos[1] or dt != self._bdt[0]:
            self._fill(dt)
            k = 0
        pos[0] = k + 1
        return self._gblk[k]

    def _fill(self, dt: float) -> None:
        """The next :data:`BLOCK` steps of ``dt`` from the current phase (what :meth:`_one_step` gives)."""
        n, nb = BLOCK, self.n_basis
        self._s, self._t, self._g = s0, t0, g0 = self.s, self.t, self.g
        factor = math.exp(-dt / self.tau_s)
        s, t = np.empty(n), np.empty(n)
        kern = load_kernels("compliant_hand.controllers.kernels")
        g = np.empty((n, nb))
        if kern is not None:
            d = np.empty((n, nb))
            kern.basis_block(s0, t0, factor, dt, self.centres, self._neg_half_h, s, t, d)
            w = np.exp(d, out=d)
            kern.basis_normalise(w, self._ones, g0, g)
        else:
            phase, time = s0, t0
            for k in range(n):
                phase *= factor
                time += dt
                s[k], t[k] = phase, time
            d = s[:, None] - self.centres
            d *= d
            d *= self._neg_half_h
            w = np.exp(d, out=d)
            prev = g0
            for k in range(n):
                total = w[k].dot(self._ones)
                g[k] = w[k] / total if total > 0.0 else prev  # underflow everywhere: keep g
                prev = g[k]
        g.setflags(write=False)
        self._sblk, self._tblk, self._gblk = s.tolist(), t.tolist(), g
        if self._G is not None:
            self._G[:n] = g
        self._pos[0], self._pos[1], self._bdt[0] = 0, n, dt

    def _one_step(self, dt: float) -> np.ndarray:
        """One step computed on its own (the reference :meth:`step` agrees with)."""
        if not self.freeze:
            s = self.s * math.exp(-dt / self.tau_s)
            t = self.t + dt
            d = s - self.centres
            d *= d
            d *= self._neg_half_h
            w = np.exp(d, out=d)
            total = w.dot(self._ones)
            # else: every Gaussian underflowed (s far beyond the last centre): keep g
            g = w / total if total > 0.0 else self.g
            self._s, self._t, self._g = s, t, g
            self._pos[0], self._bdt[0] = 0, math.nan  # the block no longer continues from here
            if self._G is not None:
                self._G[0] = g  # at cursor 0, G[0] holds the current g (what a frozen step reads)
        return self.g

    def params(self) -> dict:
        """JSON-serialisable description."""
        return {
            "n_basis": self.n_basis,
            "tau_s": self.tau_s,
            "duration": self.duration,
            "centres": self.centres.tolist(),
            "widths": self.widths.tolist(),
            "freeze_phase": self.freeze,
        }


def gaussian_basis(s: float, centres: npt.ArrayLike, widths: npt.ArrayLike) -> np.ndarray:
    """Normalised Gaussian basis ``g_n = ω_n / Σ ω`` with ``ω_n = exp(−½ h_n (s − c_n)²)``.

    Args:
        s: phase (dimensionless).
        centres: c_n (N,).
        widths: h_n (N,) [1/phase²].

    Returns:
        (N,) non-negative weights summing to 1. If every ω underflows to 0, the weight of
        the nearest centre is 1.
    """
    c = np.asarray(centres, dtype=float)
    h = np.asarray(widths, dtype=float)
    w = np.exp(-0.5 * h * (s - c) ** 2)
    total = w.sum()
    if total <= 0.0:
        w = np.zeros_like(c)
        w[int(np.argmin(np.abs(s - c)))] = 1.0
        return w
    return w / total
