"""The switch for the optional compiled kernels (the ``fast`` extra: numba).

The hot paths (target filter, sensor watchdog, adaptation and torque law, plant stepping,
contact readout) each have a numpy implementation, the *reference*, and a numba kernel
that computes the same numbers bit for bit (the same IEEE operations in the same order;
the reductions call the same BLAS routines numpy calls). :func:`kernels_enabled` says
which one runs: the kernels when numba imports and ``COMPLIANT_HAND_KERNELS`` is not
``numpy`` (``numba`` makes a missing numba an error instead of a silent fallback).

Kernels compile on first use and are cached on disk (numba's ``cache=True``), so the
compile cost is paid once per installation, not per process.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

from compliant_hand.exceptions import InvalidParameterError

#: Environment variable: ``auto`` (default), ``numpy`` (reference path) or ``numba``.
ENV = "COMPLIANT_HAND_KERNELS"
_CHOICES = ("auto", "numpy", "numba")
_loaded: dict[str, ModuleType | None] = {}


def kernel_mode() -> str:
    """The requested mode from :data:`ENV` (``auto``, ``numpy`` or ``numba``)."""
    mode = os.environ.get(ENV, "auto").strip().lower() or "auto"
    if mode not in _CHOICES:
        raise InvalidParameterError(f"{ENV}={mode!r}; valid: {', '.join(_CHOICES)}")
    return mode


def kernels_enabled() -> bool:
    """Whether the compiled kernels run (numba importable and not switched off)."""
    mode = kernel_mode()
    if mode == "numpy":
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        if mode == "numba":
            raise InvalidParameterError(
                f"{ENV}=numba but numba is not installed: pip install 'compliant_hand[fast]'"
            ) from None
        return False
    return True


def load_kernels(module: str) -> ModuleType | None:
    """The kernel module ``module`` (e.g. ``compliant_hand.controllers.kernels``), or None when off.

    Read once per module and mode; objects built afterwards see a changed :data:`ENV`.
    """
    key = f"{module}:{kernel_mode()}"
    if key not in _loaded:
        _loaded[key] = importlib.import_module(module) if kernels_enabled() else None
    return _loaded[key]


def compiled_entry(kernel, *args, any_layout: tuple[int, ...] = ()):
    """The compiled function of numba ``kernel`` for the types of ``args``, without numba's dispatch.

    Calling a numba dispatcher resolves every argument's type first; for a dozen arrays that
    is about half of the call's cost. The returned entry point skips that step, and with it
    the checks: it refuses an array whose items have another size (``TypeError``), but it
    takes an int64 array for a float64 one, a (3, 1) array for a vector, and any array's
    memory as laid out like the example's. So only a hot path calls it, with arrays it made
    itself or whose dtype and shape it has just checked; the positions in ``any_layout``
    (arrays from outside, e.g. a caller's vector or a MuJoCo struct field view) are compiled
    for any strides.
    """
    sig = [kernel.typeof_pyval(a) for a in args]
    for i in any_layout:
        sig[i] = sig[i].copy(layout="A")
    return kernel.compile(tuple(sig))
