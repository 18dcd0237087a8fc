"""What one robot senses in the compiled step: its noisy offsets, the forces pushed
along them, whom it saw and whether a line of sight is blocked.

Inlined into the steps (``inline="always"``); the same expressions in the same order as
the reference path (``world.medium``, ``agents.mind``). No fastmath.
"""

from __future__ import annotations

import math

import numba as nb

from world.kernel.geometry import _blocked
from world.kernel.rng import key, uniform1
from world.kernel.sight import _walls_between, sight_blocked

SQRT3 = math.sqrt(3.0)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _noise_factor(seed, robot, tick, purpose, extra, sigma):
    u = uniform1(key(seed, robot, tick, purpose, extra), 1)
    return 1.0 + sigma * SQRT3 * (2.0 * u - 1.0)


@nb.njit(cache=True, inline="always", error_model="numpy")
def sensed(e0, e1, e2, rn, dim, noisy, seed, i, tick, purpose, extra, sigma):
    """What robot ``i`` senses of the true offset ``e`` (length ``rn``): with sensor
    noise, ``e`` scaled by its factor and the length of that. Returns (e0, e1, e2, rn)."""
    if noisy:
        fac = _noise_factor(seed, i, tick, purpose, extra, sigma)
        e0 = e0 * fac
        e1 = e1 * fac
        e2 = e2 * fac
        rn2 = e0 * e0 + e1 * e1
        if dim == 3:
            rn2 = rn2 + e2 * e2
        rn = math.sqrt(rn2)
    return e0, e1, e2, rn


@nb.njit(cache=True, inline="always", error_model="numpy")
def push(f0, f1, f2, s, e0, e1, e2):
    """The force ``f`` after a magnitude ``s`` per unit length along the offset ``e``
    (positive ``s`` pushes away from what ``e`` points at)."""
    return f0 - s * e0, f1 - s * e1, f2 - s * e2


@nb.njit(cache=True, inline="always", error_model="numpy")
def saw(vis_ids, nvis, i, j):
    """Robot ``i`` saw robot ``j``: counted in ``nvis (N,)``, the first K ids kept in
    ``vis_ids (N, K)``."""
    c = nvis[i]
    if c < vis_ids.shape[1]:
        vis_ids[i, c] = j
    nvis[i] = c + 1


@nb.njit(cache=True, inline="always", error_model="numpy")
def occluded(p, i, j, dim, certify, geo, sight):
    """Whether an obstacle or a wall blocks the line of sight between robots ``i`` and
    ``j`` (tested from the lower id): through the certificates (``world.kernel.sight``)
    or directly. geo, sight: as :func:`world.kernel.laws.robot_pair` groups them."""
    obs_b, rad_b, occ, oit, meta_b, wseg_b, whalf_b, wcnt_all, wnear, wreach, nobs, nwall = geo
    lo, hi = min(i, j), max(i, j)
    if certify:
        sst, sm2, sat, sight_cap = sight
        return sight_blocked(p, lo, hi, (obs_b, rad_b, occ, oit, meta_b), wseg_b, whalf_b,
                             wcnt_all, wnear, wreach, sst, sm2, sat, sight_cap)
    return ((nobs > 0 and _blocked(p, lo, hi, obs_b, rad_b, occ, oit, meta_b, dim))
            or (nwall > 0 and _walls_between(p, lo, hi, wseg_b, whalf_b, wcnt_all, wnear)))
