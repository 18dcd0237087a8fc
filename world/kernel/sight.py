"""Lines of sight with certificates (numba): a pair's answer is reused while neither
robot has moved far enough from where it was tested to change it.

The answer of a sight test (does an obstacle or a wall block the segment between two
robots?) is a distance compared with a radius. Moving the ends of a segment by ``d_lo``
and ``d_hi`` moves each of its points by at most ``max(d_lo, d_hi)`` (the point at
``t`` by ``(1 - t) d_lo + t d_hi``), so its distance to any disc or wall changes by at
most that much. A test that finds the answer ``margin`` units from flipping therefore
stands while both robots stay within ``margin`` of where they were when it was made.
A pair's certificate stores those two positions and ``margin**2``; checking it costs
two squared distances. Sound by construction:

- the decisions use ``world.medium``'s expressions unchanged (``_blocked`` and
  ``wall_blocks`` of ``world.kernel.geometry`` decide; this module only measures how
  far each decision is from flipping), and the margin is cut by a slack (1e-6 plus
  1e-9 of the coordinates' size) that covers every rounding of the computed distances,
  so a certified answer is the answer the reference computes;
- positions are compared as the kernel sees them, so resets, stage rules and any
  position set from outside count as moves; a non-finite position never matches.

A clear segment's margin looks at most ``cap`` units beyond the nearest blocker:
obstacles are scanned within their radius plus the cap; walls from both robots' near
lists (a wall in neither is at least ``wreach - L/2`` from the segment, L its length).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from world.kernel.geometry import (
    centre_distance,
    point_segment_distance,
    segment_cells,
    wall_blocks,
)

# How far beyond the nearest blocker a clear certificate looks, in units of the
# desired distance R: a speed setting only (answers are exact at any cap). Timed on the
# rooms world at 0.2, 0.4 and 1.0 R: the same within this machine's noise (docs/worlds.md).
SIGHT_CAP_R = 0.4
_SLACK_REL, _SLACK_ABS = 1e-9, 1e-6


def sight_cache(b: int, n: int, d: int, enabled: bool):
    """Empty certificates for B environments of N robots in D dimensions:
    ``(state (B, N, N) int8, margin2 (B, N, N), at (B, N, N, 2 D))``; ``state`` 0 none,
    1 clear, 2 blocked; ``at[lo, hi]`` the two positions tested. Disabled (occlusion
    off, or too many pairs): arrays of one pair, never read."""
    if not enabled:
        return np.zeros((b, 1, 1), np.int8), np.zeros((b, 1, 1)), np.zeros((b, 1, 1, 2 * d))
    return np.zeros((b, n, n), np.int8), np.zeros((b, n, n)), np.zeros((b, n, n, 2 * d))


def sight_cache_fits(b: int, n: int) -> bool:
    """Dense pair arrays only while they stay small (41 bytes a pair in 2D)."""
    return b * n * n <= 1024 * 1024


@nb.njit(cache=True, error_model="numpy")
def _obstacle_sight(pos, lo, hi, obs, rad, ocells, oitems, ometa, dim, cap):
    """``(blocked, margin)``: blocked exactly as ``_blocked``; margin a lower bound of
    how far the segment is from changing that answer (at most ``cap``)."""
    reach = (ometa[6] + cap) * (1.0 + _SLACK_REL) + _SLACK_ABS
    x_lo, x_hi, y_lo, y_hi, gx0, gx1, gy0, gy1 = segment_cells(pos, lo, hi, reach, ometa)
    onx = int(ometa[3])
    margin = cap
    for gy in range(gy0, gy1 + 1):
        for gx in range(gx0, gx1 + 1):
            c = gy * onx + gx
            for s in range(ocells[c], ocells[c + 1]):
                m = oitems[s]
                if dim == 2:
                    lim = (rad[m] + cap) * (1.0 + _SLACK_REL) + _SLACK_ABS
                    if (obs[m, 0] < x_lo - lim or obs[m, 0] > x_hi + lim
                            or obs[m, 1] < y_lo - lim or obs[m, 1] > y_hi + lim):
                        continue  # at least cap beyond its radius
                dist = centre_distance(pos, lo, hi, obs, m, dim)
                if dist < rad[m]:
                    return True, rad[m] - dist
                margin = min(margin, dist - rad[m])
    return False, margin


@nb.njit(cache=True, error_model="numpy")
def _crossing_distance(px, py, qx, qy, ax, ay, bx, by, c1, c2):
    """Segment-segment distance of pq and ab: 0 when they cross, else the least of the
    four end-to-segment distances (``wall_blocks``' expressions); c1, c2 the cross
    products of p and q against ab."""
    c3 = (qx - px) * (ay - py) - (qy - py) * (ax - px)
    c4 = (qx - px) * (by - py) - (qy - py) * (bx - px)
    if c1 * c2 < 0.0 and c3 * c4 < 0.0:
        return 0.0
    d = point_segment_distance(ax, ay, bx, by, px, py)
    d = min(d, point_segment_distance(ax, ay, bx, by, qx, qy))
    d = min(d, point_segment_distance(px, py, qx, qy, ax, ay))
    return min(d, point_segment_distance(px, py, qx, qy, bx, by))


@nb.njit(cache=True, error_model="numpy")
def wall_clearance(px, py, qx, qy, ax, ay, bx, by):
    """A lower bound of the distance between segments pq and ab: the gap between their
    boxes, the distance of pq from ab's line when both ends lie beyond it on one side,
    else the distance itself."""
    gap = max(min(ax, bx) - max(px, qx), min(px, qx) - max(ax, bx),
              min(ay, by) - max(py, qy), min(py, qy) - max(ay, by), 0.0)
    abx = bx - ax
    aby = by - ay
    c1 = abx * (py - ay) - aby * (px - ax)
    c2 = abx * (qy - ay) - aby * (qx - ax)
    ab2 = abx * abx + aby * aby
    if ab2 > 0.0 and ((c1 > 0.0 and c2 > 0.0) or (c1 < 0.0 and c2 < 0.0)):
        return max(gap, min(abs(c1), abs(c2)) / math.sqrt(ab2))
    return max(gap, _crossing_distance(px, py, qx, qy, ax, ay, bx, by, c1, c2))


@nb.njit(cache=True, error_model="numpy")
def _gap(px, py, qx, qy, ax, ay, bx, by):
    """The gap between the boxes of segments pq and ab (<= 0 when they overlap)."""
    return max(min(ax, bx) - max(px, qx), min(px, qx) - max(ax, bx),
               min(ay, by) - max(py, qy), min(py, qy) - max(ay, by))


@nb.njit(cache=True, error_model="numpy")
def _wall_sight(pos, lo, hi, wseg, whalf, cnt, items, cap):
    """``(blocked, margin)`` of the walls: blocked exactly as ``wall_blocks`` over
    pos[lo]'s near list (which holds every wall that can block); a clear margin over the
    near lists of both ends.

    A wall whose clearance (a lower bound of its distance) is beyond its thickness by
    more than any rounding cannot block (``wall_blocks`` would say False): only the
    others are decided by ``wall_blocks``.
    """
    px, py, qx, qy = pos[lo, 0], pos[lo, 1], pos[hi, 0], pos[hi, 1]
    margin = cap
    for t in range(cnt[lo]):
        w = items[lo, t]
        ax, ay, bx, by = wseg[w, 0], wseg[w, 1], wseg[w, 2], wseg[w, 3]
        gap = _gap(px, py, qx, qy, ax, ay, bx, by) - whalf[w]
        if gap >= margin and gap > _SLACK_REL * whalf[w] + _SLACK_ABS:
            continue  # its box alone keeps it clear and beyond the margin
        clear = wall_clearance(px, py, qx, qy, ax, ay, bx, by) - whalf[w]
        if clear <= _SLACK_REL * whalf[w] + _SLACK_ABS and wall_blocks(
                px, py, qx, qy, ax, ay, bx, by, whalf[w]):
            abx = bx - ax
            aby = by - ay
            c1 = abx * (py - ay) - aby * (px - ax)
            c2 = abx * (qy - ay) - aby * (qx - ax)
            return True, whalf[w] - _crossing_distance(px, py, qx, qy, ax, ay, bx, by, c1, c2)
        margin = min(margin, clear)
    s = 0  # both lists ascend: walk lo's beside hi's and skip the walls already seen
    for t in range(cnt[hi]):
        w = items[hi, t]
        while s < cnt[lo] and items[lo, s] < w:
            s += 1
        if s < cnt[lo] and items[lo, s] == w:
            continue
        ax, ay, bx, by = wseg[w, 0], wseg[w, 1], wseg[w, 2], wseg[w, 3]
        if _gap(px, py, qx, qy, ax, ay, bx, by) - whalf[w] < margin:
            margin = min(margin, wall_clearance(px, py, qx, qy, ax, ay, bx, by) - whalf[w])
    return False, margin


@nb.njit(cache=True, error_model="numpy")
def sight_blocked(pos, lo, hi, ogrid, wseg, whalf, cnt, items, wreach, state, margin2, at,
                  cap):
    """True if an obstacle or a wall blocks the sight line pos[lo] -> pos[hi] (lo < hi),
    from the pair's certificate when it holds; else tested and certified anew.

    ogrid: obs ``(M, D)``, rad ``(M,)`` and their static grid (ocells, oitems, ometa);
    walls ``wseg (W, 4)``, ``whalf (W,)`` with each robot's near list (``cnt (N,)``,
    ``items (N, K)``, built for ``wreach`` >= the segment's length beyond a wall's
    thickness); state, margin2 ``(N, N)``, at ``(N, N, 2 D)`` (``sight_cache``).
    """
    dim = pos.shape[1]
    st = state[lo, hi]
    if st != 0:
        d_lo = 0.0
        d_hi = 0.0
        for k in range(dim):
            e = pos[lo, k] - at[lo, hi, k]
            d_lo = d_lo + e * e
            e = pos[hi, k] - at[lo, hi, dim + k]
            d_hi = d_hi + e * e
        if d_lo <= margin2[lo, hi] and d_hi <= margin2[lo, hi]:
            return st == 2
    return _sight_test(pos, lo, hi, ogrid, wseg, whalf, cnt, items, wreach, state, margin2,
                       at, cap)


@nb.njit(cache=True, error_model="numpy")
def _sight_test(pos, lo, hi, ogrid, wseg, whalf, cnt, items, wreach, state, margin2, at, cap):
    """The test behind :func:`sight_blocked`: decide, measure the margin, certify."""
    obs, rad, ocells, oitems, ometa = ogrid
    dim = pos.shape[1]
    blocked = False
    margin = cap
    if obs.shape[0] > 0:
        blocked, margin = _obstacle_sight(pos, lo, hi, obs, rad, ocells, oitems, ometa,
                                          dim, cap)
    if not blocked and wseg.shape[0] > 0:
        length = math.sqrt((pos[hi, 0] - pos[lo, 0]) ** 2 + (pos[hi, 1] - pos[lo, 1]) ** 2)
        wcap = min(cap, wreach - 0.5 * length)  # a wall in neither list is that far
        blocked, wm = _wall_sight(pos, lo, hi, wseg, whalf, cnt, items, wcap)
        margin = wm if blocked else min(margin, wm)
    size = 0.0
    for k in range(dim):
        size = size + abs(pos[lo, k]) + abs(pos[hi, k])
    margin = margin - (_SLACK_ABS + _SLACK_REL * size)
    if margin > 0.0:  # also False for a NaN margin
        state[lo, hi] = 2 if blocked else 1
        margin2[lo, hi] = margin * margin
        for k in range(dim):
            at[lo, hi, k] = pos[lo, k]
            at[lo, hi, dim + k] = pos[hi, k]
    else:
        state[lo, hi] = 0
    return blocked


@nb.njit(cache=True, error_model="numpy")
def _walls_between(pos, lo, hi, wseg, whalf, cnt, items):
    """True if a wall of pos[lo]'s near list blocks the sight line lo -> hi."""
    for t in range(cnt[lo]):
        w = items[lo, t]
        if wall_blocks(pos[lo, 0], pos[lo, 1], pos[hi, 0], pos[hi, 1], wseg[w, 0],
                       wseg[w, 1], wseg[w, 2], wseg[w, 3], whalf[w]):
            return True
    return False
