"""Who perceives whom in one environment as per-robot lists, found in a cell grid.

``world.kernel.visible.visibility`` answers with an ``(N, N)`` matrix from every pair: at
10,000 robots that is 50 million pair tests and a 100 MB matrix per tick, which the
world's perception then turns back into lists. :func:`visible_lists` tests only the
pairs of neighbouring cells (the cells at least the range wide) with the same
arithmetic in the same order (the pair from its lower id, the offset to the higher, the
squared distance, the prefilter, the line of sight), so its lists are that matrix's
rows exactly (tests/test_visible_lists.py): ids ascending, -1 padding. The pair test is
written here again, not shared with ``visibility``, on purpose: that loop over every pair
is the independent check these lists are held to.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from world.kernel.geometry import _blocked
from world.kernel.neighbours import _PREFILTER, grid_robots, robot_grid
from world.kernel.sight import _walls_between, sight_blocked
from world.kernel.walls import _near_walls, _near_width


@nb.njit(cache=True, error_model="numpy")
def _grow(a, need):
    out = np.empty(max(2 * a.shape[0], need), a.dtype)
    out[:a.shape[0]] = a
    return out


@nb.njit(cache=True, error_model="numpy")
def visible_lists(pos, scene, rng, occlusion, sight_state, sight_margin2, sight_at, sight_cap):
    """``(ids (N, K) int64, counts (N,) int64)``: robot i perceives ``ids[i, :counts[i]]``
    (ascending; -1 beyond), K the largest count. The arguments of
    ``world.kernel.visible.visibility``, the same answers."""
    obs, rad, ocells, oitems, ometa, wseg, whalf, wcells, witems, wmeta = scene
    n, dim = pos.shape
    pre2 = rng * rng * _PREFILTER
    nwall = wseg.shape[0]
    certify = occlusion and sight_state.shape[0] == n
    wcnt = np.zeros(n, np.int64)
    wgrid = wmeta[5] >= rng
    wnear = np.empty((n, _near_width(wcells, nwall, wgrid)), np.int64)
    if occlusion and nwall > 0:
        _near_walls(pos, n, wseg, whalf, wcells, witems, wmeta, wgrid, rng, wcnt, wnear,
                    np.empty((n, wnear.shape[1], 2)))
    counts = np.zeros(n, np.int64)
    if n == 0:
        return np.full((0, 0), -1, np.int64), counts
    rgrid = robot_grid(pos, n, False, math.sqrt(pre2))
    buf, rbuf = np.empty(n, np.int64), np.empty(n)
    lo, hi = np.empty(16 * n, np.int64), np.empty(16 * n, np.int64)
    npairs = 0
    for i in range(n):
        cnt = grid_robots(i, dim, pre2, pos, rgrid, buf, rbuf)
        for s in range(cnt):
            j, r2 = buf[s], rbuf[s]
            if r2 > pre2 or not (math.sqrt(r2) <= rng):
                continue
            if occlusion and (
                    sight_blocked(pos, i, j, (obs, rad, ocells, oitems, ometa), wseg, whalf,
                                  wcnt, wnear, rng, sight_state, sight_margin2, sight_at,
                                  sight_cap) if certify else (
                    _blocked(pos, i, j, obs, rad, ocells, oitems, ometa, dim)
                    or (nwall > 0 and _walls_between(pos, i, j, wseg, whalf, wcnt, wnear)))):
                continue
            if npairs == lo.shape[0]:
                lo, hi = _grow(lo, npairs + 1), _grow(hi, npairs + 1)
            lo[npairs], hi[npairs] = i, j
            npairs += 1
            counts[i] += 1
            counts[j] += 1
    k = 0
    for i in range(n):
        k = max(k, counts[i])
    ids = np.full((n, k), -1, np.int64)
    fill = np.zeros(n, np.int64)
    # pairs come by ascending lower id, then ascending higher id: a robot's lower
    # partners reach its row first (ascending), its higher ones after (ascending)
    for p in range(npairs):
        i, j = lo[p], hi[p]
        ids[i, fill[i]] = j
        fill[i] += 1
        ids[j, fill[j]] = i
        fill[j] += 1
    return ids, counts


@nb.njit(cache=True, error_model="numpy")
def sensed_mask(pos, centres, radii, margin):
    """``world.medium.sensed`` for one environment, compiled: ``(N, K)`` bool, robot i
    senses entry m of its list when ``|centres[i, m] - pos[i]| <= radii[m] + margin``
    (the same operations in the same order). pos ``(N, D)``, centres ``(N, K, D)``
    (a broadcast view will do), radii ``(K,)``."""
    n, k, dim = centres.shape
    out = np.empty((n, k), np.bool_)
    for i in range(n):
        for m in range(k):
            e = centres[i, m, 0] - pos[i, 0]
            r2 = e * e
            for c in range(1, dim):
                e = centres[i, m, c] - pos[i, c]
                r2 = r2 + e * e
            out[i, m] = np.sqrt(r2) <= radii[m] + margin
    return out


@nb.njit(cache=True, error_model="numpy")
def robots_seen_plain(pos, ids, spin):
    """``world.perceive``'s robots without sensor noise, compiled: the offsets
    ``pos[j] - pos[i]`` ``(N, K, D)`` and the spins ``(N, K)`` int8 of the robots
    ``ids (N, K)`` (-1: an empty slot, 0.0 and 0 there)."""
    n, k = ids.shape
    dim = pos.shape[1]
    rel = np.zeros((n, k, dim))
    spins = np.zeros((n, k), np.int8)
    for i in range(n):
        for s in range(k):
            j = ids[i, s]
            if j >= 0:
                for c in range(dim):
                    rel[i, s, c] = pos[j, c] - pos[i, c]
                spins[i, s] = spin[j]
    return rel, spins


@nb.njit(cache=True, error_model="numpy")
def visibility(pos, scene, rng, occlusion, sight_state, sight_margin2, sight_at, sight_cap):
    """Who perceives whom in one environment: ``(N, N)`` bool, as ``world.medium``.

    pos ``(N, D)``; scene: obs ``(M, D)``, rad ``(M,)``, the static grid of
    ``world.kernel.grids.obstacle_grids`` for this environment (``ocells (C+1,)``,
    ``oitems (M,)``, ``ometa (7,)``), walls ``wseg (W, 4)``, ``whalf (W,)`` and this
    environment's ``world.kernel.geometry.wall_grids`` (``wcells, witems, wmeta``);
    sight_*: the line-of-sight certificates of ``world.kernel.sight`` for this
    environment (used when ``sight_state`` is ``(N, N)``; a certificate is geometry, so
    one set serves every range). Pairs are tested once (i < j) and mirrored.
    """
    obs, rad, ocells, oitems, ometa, wseg, whalf, wcells, witems, wmeta = scene
    n, dim = pos.shape
    vis = np.zeros((n, n), np.bool_)
    pre2 = rng * rng * _PREFILTER
    nwall = wseg.shape[0]
    certify = occlusion and sight_state.shape[0] == n
    wcnt = np.zeros(n, np.int64)
    wgrid = wmeta[5] >= rng
    wnear = np.empty((n, _near_width(wcells, nwall, wgrid)), np.int64)
    if occlusion and nwall > 0:
        _near_walls(pos, n, wseg, whalf, wcells, witems, wmeta, wgrid, rng, wcnt, wnear,
                    np.empty((n, wnear.shape[1], 2)))
    for i in range(n):
        for j in range(i + 1, n):
            r2 = 0.0
            for k in range(dim):
                e = pos[j, k] - pos[i, k]
                r2 = e * e if k == 0 else r2 + e * e
            if r2 > pre2 or not (math.sqrt(r2) <= rng):
                continue
            if occlusion and (
                    sight_blocked(pos, i, j, (obs, rad, ocells, oitems, ometa), wseg, whalf,
                                  wcnt, wnear, rng, sight_state, sight_margin2, sight_at,
                                  sight_cap) if certify else (
                    _blocked(pos, i, j, obs, rad, ocells, oitems, ometa, dim)
                    or (nwall > 0 and _walls_between(pos, i, j, wseg, whalf, wcnt, wnear)))):
                continue
            vis[i, j] = True
            vis[j, i] = True
    return vis


@nb.njit(cache=True, error_model="numpy")
def visibility_batch(pos, scene, rng, occlusion, live, sight_state, sight_margin2, sight_at,
                     sight_cap):
    """:func:`visibility` for B environments in one call: ``(B, N, N)`` bool.

    pos ``(B, N, D)``; scene: :func:`visibility`'s, stacked (``(B, ...)`` each); live
    ``(B,)``: environments to compute (others all False); sight_*: ``(B, ...)``
    certificates (``world.kernel.sight.sight_cache``).
    """
    obs, rad, ocells, oitems, ometa, wseg, whalf, wcells, witems, wmeta = scene
    b, n, _ = pos.shape
    out = np.zeros((b, n, n), np.bool_)
    for e in range(b):
        if live[e]:
            one = (obs[e], rad[e], ocells[e], oitems[e], ometa[e], wseg[e], whalf[e],
                   wcells[e], witems[e], wmeta[e])
            out[e] = visibility(pos[e], one, rng, occlusion, sight_state[e], sight_margin2[e],
                                sight_at[e], sight_cap)
    return out
