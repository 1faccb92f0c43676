"""Where the control step's state lives: the rows and entries of the preallocated buffers.

The numpy reference code and the compiled kernels (:mod:`~compliant_hand.controllers.kernels`)
update the same buffers in place, so both read their layout from here. A controller packs
its target filter's, sensor watchdog's and its own state into three arrays (``_R`` per-joint
rows, ``_S`` float scalars, ``_I`` integer flags and counters); the adaptive controller adds
its weights (``_TH``) and a copy of its basis block (``_G``). All are views of one float64
*arena* (:func:`arena_offsets`; ``_I`` is an int64 view), so that one compiled call of the
whole step takes a single array for all of the state.
"""

from __future__ import annotations

# TargetFilter: _buf rows (nv each), _fs and _st entries
F_LO, F_HI, F_VMAX, F_STEP, F_VALID, F_TARGET, F_RAW = range(7)
FILTER_ROWS = 7
FS_SINCE, FS_STALE_AFTER, FS_STEP_DT = range(3)
FILTER_FLOATS = 3
ST_HAVE_VALID, ST_HAVE_TARGET, ST_HAVE_RAW, ST_STALE, ST_RATE_LIMITED, ST_HAS_STALE = range(6)
ST_COUNT = 6  # _st[ST_COUNT:] are the counters, in TargetFilter.COUNTERS order
C_STEPS, C_NONFINITE, C_CLIPPED, C_RATE, C_STALE_STEPS, C_STALE_EVENTS = range(6, 12)
C_NONFINITE_VELOCITY = 12
FILTER_INTS = 13

# SensorWatchdog: _buf rows, _fs and _st entries (its _flags rows: frozen, flagged)
W_VLIM, W_THR, W_JUMP, W_PREV, W_STILL, W_HOLD, W_SCALE = range(7)
WATCHDOG_ROWS = 7
WF_DT, WF_NOISE, WF_MARGIN, WF_FROZEN_TIME, WF_HOLD_TIME, WF_RAMP, WF_FLOOR = range(7)
WATCHDOG_FLOATS = 7
WS_HAVE_PREV, WS_TIMING, WS_ACTIVE, WS_FROZEN, WS_JUMPS, WS_FLAGGED = range(6)
WS_COUNT = 3
WATCHDOG_INTS = 6

# Controller: its own rows (effort limit, its negative, the last torque) and entries
CB_EFFORT, CB_NEG, CB_LAST = range(3)
CS_HAVE_TAU, CS_SAT, CS_SAT_STEPS, CS_STEPS, CS_STATUS = range(5)
# CS_STATUS after a compiled step: done; τ not finite (nothing counted); the phase basis needs
# its next block (nothing done); done, with the constant gains scaled by the sensor watchdog
STATUS_OK, STATUS_NONFINITE, STATUS_FILL, STATUS_SCALED = range(4)
# The compiled step's constants: whether a sensor watchdog runs; N, the number of basis functions
STEP_HAS_WD, STEP_NB = range(2)

# AdaptiveImpedanceController: pj blocks (3, nv) each, afs and aflags entries
P_BASE, P_LO, P_HI, P_RATES, P_RATES_DT, P_RATES_PER_M = range(6)
ADAPTIVE_BLOCKS = 6
AF_SCALE, AF_CACHED_DT, AF_A, AF_B, AF_RAMP, AF_FLOOR = range(6)
ADAPTIVE_FLOATS = 6
AG_FORGETTING, AG_BOUNDS, AG_INERTIA, AG_HAS_RAMP = range(4)
ADAPTIVE_INTS = 4

# PhaseBasis: the block cursor (next step, block size, frozen) and the block's dt
B_NEXT, B_SIZE, B_FROZEN = range(3)
#: Steps of one precomputed block of the phase basis (``PhaseBasis.step``; 0.5 s at 1 kHz).
BASIS_BLOCK = 512

# The packed controller arrays: [start, stop) of each part
R_FILTER = (0, 7)
R_WATCHDOG = (7, 14)
R_CONTROL = (14, 17)
R_PI = 17
R_GAINS = (18, 21)  # constant K_s, K_d, v of the fixed-gain controllers
R_ADAPTIVE = (21, 21 + 3 * ADAPTIVE_BLOCKS)
R_SCRATCH = (R_ADAPTIVE[1], R_ADAPTIVE[1] + 2)  # the compiled step's scratch: εᵀM, bool flags
R_SIZE = R_SCRATCH[1]
S_FILTER = (0, 3)
S_WATCHDOG = (3, 10)
S_ADAPTIVE = (10, 16)
S_BASIS_DT = 16
S_SIZE = 17
I_FILTER = (0, 13)
I_WATCHDOG = (13, 19)
I_CONTROL = (19, 24)
I_ADAPTIVE = (24, 28)
I_BASIS = (28, 31)
I_STEP = (31, 33)
I_SIZE = 33


def arena_offsets(nv: int, n_basis: int = 0) -> tuple[int, int, int, int, int]:
    """Where ``_S``, ``_I``, ``_TH`` (3, 3, nv, N) and ``_G`` (BASIS_BLOCK, N) start in the arena; its size.

    ``_R`` (R_SIZE, nv) starts at 0. The kernels compute the same offsets from ``nv`` and N.
    """
    s = R_SIZE * nv
    i = s + S_SIZE
    th = i + I_SIZE
    g = th + 9 * nv * n_basis
    return s, i, th, g, g + BASIS_BLOCK * n_basis


# Output block of one compiled step (rows of nv)
O_TARGET, O_E, O_EPS, O_TAU_M, O_TAU, O_RAW, O_K, O_D, O_FF = range(9)
OUT_ROWS = 9
