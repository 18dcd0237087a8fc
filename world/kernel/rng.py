"""Counter-based random numbers for the compiled kernels: the scalar twins of
``agents.rng`` (each the same expression in the same order as its numpy original).
"""

from __future__ import annotations

import numba as nb
import numpy as np

_M1 = np.uint64(0xBF58476D1CE4E5B9)

_M2 = np.uint64(0x94D049BB133111EB)

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)

_TO_UNIT = 1.0 / 9007199254740992.0



@nb.njit(cache=True, error_model="numpy")
def _mix(z):
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


@nb.njit(cache=True, error_model="numpy")
def key(seed, robot, tick, purpose, extra):
    """Bit-identical to ``agents.rng.key`` for non-negative int64 inputs."""
    z = _mix(np.uint64(seed) * _GOLDEN + np.uint64(purpose))
    z = _mix(z + np.uint64(robot) * _GOLDEN)
    z = _mix(z + np.uint64(tick) * _GOLDEN)
    z = _mix(z + np.uint64(extra) * _GOLDEN)
    return z


@nb.njit(cache=True, error_model="numpy")
def uniform1(k, i):
    """The i-th uniform (1-based) of key k, as ``agents.rng.uniform``."""
    z = _mix(k + np.uint64(i) * _GOLDEN)
    return np.float64(z >> np.uint64(11)) * _TO_UNIT
