"""Scalar twins of ``agents.rng`` and ``agents.laws`` for the compiled kernels (numba).

Each function computes, for one robot and one pair, the same expression in the same
order as its numpy original, so the kernels stay bit-identical to the reference path.
No fastmath: contraction into FMA would change the last bit.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_TO_UNIT = 1.0 / 9007199254740992.0


# ----------------------------------------------------------------------------- rng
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


# ----------------------------------------------------------------------------- laws
@nb.njit(cache=True, error_model="numpy")
def pair_magnitude(law, g, base, r, desired):
    """Scalar twin of ``agents.laws.pair_magnitude``; g: genome row ``(G,)``."""
    if law == 1:
        eps = g[base]
        c = g[base + 1]
        d = g[base + 2]
        fmax = g[base + 3]
        inv = 1.0 / r
        q = desired * inv
        q2 = q * q
        q6 = q2 * q2 * q2
        q12 = q6 * q6
        f = 24.0 * eps * (2.0 * d * q12 - c * q6) * inv
    else:
        big_g = g[base]
        p = g[base + 1]
        fmax = g[base + 2]
        mag = big_g / math.pow(r, p)
        f = mag if r < desired else -mag
    return min(max(f, -fmax), fmax)


@nb.njit(cache=True, error_model="numpy")
def law_block(law):
    """Alleles per interaction block: 4 Lennard-Jones, 3 Newtonian (a user law's kernel,
    built by ``world.kernel_factory``, has its own)."""
    return 4 if law == 1 else 3


@nb.njit(cache=True, error_model="numpy")
def robot_robot(law, g, r, desired):
    f = pair_magnitude(law, g, 0, r, desired)
    if law == 0 and not (r <= 1.5 * desired):  # the Newtonian cut-off
        f = 0.0
    return f


@nb.njit(cache=True, error_model="numpy")
def obstacle_robot(law, g, r, sense, inner):
    block = law_block(law)
    f = pair_magnitude(law, g, block, r, sense)
    f = max(f, 0.0)
    if r < inner:
        f = g[2 * block - 1]
    return f


@nb.njit(cache=True, error_model="numpy")
def goal_robot(law, g, r, desired, model=0):
    """Twin of ``agents.laws.goal_robot``: 0 particle, 1 constant, 2 true distance."""
    block = law_block(law)
    if model == 1:
        return -g[3 * block - 1]
    if model == 2:
        return pair_magnitude(law, g, 2 * block, r, desired)
    r_eff = min(r, 1.5 * desired)
    return pair_magnitude(law, g, 2 * block, r_eff, desired)
