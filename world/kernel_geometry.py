"""Geometry of the compiled kernels (numba): lines of sight and walls.

Scalar twins of ``world.medium``: the same expressions in the same order, so the
kernels decide every line of sight, wall contact and wall sensing bit for bit as the
reference. Walls are 2D capsules: the points within ``half`` (half the thickness) of
the segment ``a -> b`` (``walls[w] = ax, ay, bx, by``).
"""

from __future__ import annotations

import math

import numba as nb

# A box test skips a wall only when its bounding box is farther than ``reach`` by
# more than any rounding of the exact distance could close: never a changed answer.
_SLACK_REL, _SLACK_ABS = 1e-9, 1e-6


@nb.njit(cache=True, inline="always", error_model="numpy")
def _cell_of(x, x0, cell, nx):
    return min(max(int((x - x0) / cell), 0), nx - 1)


@nb.njit(cache=True, error_model="numpy")
def _blocked(pos, lo, hi, obs, rad, ocells, oitems, ox0, oy0, ocell, onx, ony, scan, dim):
    """True if an obstacle blocks the segment pos[lo] -> pos[hi] (lo < hi).

    Scans ``scan`` cells around pos[lo]: every obstacle within the pair's reach.
    """
    cx = _cell_of(pos[lo, 0], ox0, ocell, onx)
    cy = _cell_of(pos[lo, 1], oy0, ocell, ony)
    for gy in range(max(cy - scan, 0), min(cy + scan + 1, ony)):
        for gx in range(max(cx - scan, 0), min(cx + scan + 1, onx)):
            c = gy * onx + gx
            for s in range(ocells[c], ocells[c + 1]):
                m = oitems[s]
                den = 0.0
                num = 0.0
                for k in range(dim):
                    ab = pos[hi, k] - pos[lo, k]
                    ca = obs[m, k] - pos[lo, k]
                    if k == 0:
                        den = ab * ab
                        num = ca * ab
                    else:
                        den = den + ab * ab
                        num = num + ca * ab
                q = num / den if den > 0.0 else 0.0
                q = min(max(q, 0.0), 1.0)
                d2 = 0.0
                for k in range(dim):
                    ab = pos[hi, k] - pos[lo, k]
                    e = (pos[lo, k] + q * ab) - obs[m, k]
                    d2 = e * e if k == 0 else d2 + e * e
                if math.sqrt(d2) < rad[m]:
                    return True
    return False


@nb.njit(cache=True, inline="always", error_model="numpy")
def box_far(px, py, ax, ay, bx, by, reach):
    """True if point p is surely farther than ``reach`` from segment ab (box test)."""
    dx = max(min(ax, bx) - px, px - max(ax, bx), 0.0)
    dy = max(min(ay, by) - py, py - max(ay, by), 0.0)
    lim = reach * (1.0 + _SLACK_REL) + _SLACK_ABS
    return dx > lim or dy > lim


@nb.njit(cache=True, inline="always", error_model="numpy")
def nearest_on_segment(ax, ay, bx, by, px, py):
    """The point of segment ab nearest to p, as ``world.medium.nearest_on_segment``."""
    abx = bx - ax
    aby = by - ay
    den = abx * abx + aby * aby
    num = (px - ax) * abx + (py - ay) * aby
    q = num / den if den > 0.0 else 0.0
    q = min(max(q, 0.0), 1.0)
    return ax + q * abx, ay + q * aby


@nb.njit(cache=True, inline="always", error_model="numpy")
def point_segment_distance(ax, ay, bx, by, px, py):
    """Distance from p to segment ab, as ``world.medium.segment_distance``."""
    cx, cy = nearest_on_segment(ax, ay, bx, by, px, py)
    ex = cx - px
    ey = cy - py
    return math.sqrt(ex * ex + ey * ey)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _side(ux, uy, vx, vy):
    c = ux * vy - uy * vx
    return 1 if c > 0.0 else (-1 if c < 0.0 else 0)


@nb.njit(cache=True, error_model="numpy")
def wall_blocks(px, py, qx, qy, ax, ay, bx, by, half):
    """True if the capsule (ab, half) blocks the sight line pq, as ``world.medium``."""
    lim = half * (1.0 + _SLACK_REL) + _SLACK_ABS
    if (max(px, qx) < min(ax, bx) - lim or min(px, qx) > max(ax, bx) + lim
            or max(py, qy) < min(ay, by) - lim or min(py, qy) > max(ay, by) + lim):
        return False
    s1 = _side(bx - ax, by - ay, px - ax, py - ay)
    s2 = _side(bx - ax, by - ay, qx - ax, qy - ay)
    s3 = _side(qx - px, qy - py, ax - px, ay - py)
    s4 = _side(qx - px, qy - py, bx - px, by - py)
    if s1 * s2 < 0 and s3 * s4 < 0:
        return True
    d = point_segment_distance(ax, ay, bx, by, px, py)
    d = min(d, point_segment_distance(ax, ay, bx, by, qx, qy))
    d = min(d, point_segment_distance(px, py, qx, qy, ax, ay))
    d = min(d, point_segment_distance(px, py, qx, qy, bx, by))
    return d < half


@nb.njit(cache=True, error_model="numpy")
def walls_block(pos, lo, hi, walls, half):
    """True if any wall blocks the line of sight pos[lo] -> pos[hi] (lo < hi).

    walls ``(W, 4)`` ax, ay, bx, by; half ``(W,)`` half thicknesses.
    """
    for w in range(walls.shape[0]):
        if wall_blocks(pos[lo, 0], pos[lo, 1], pos[hi, 0], pos[hi, 1], walls[w, 0],
                       walls[w, 1], walls[w, 2], walls[w, 3], half[w]):
            return True
    return False
