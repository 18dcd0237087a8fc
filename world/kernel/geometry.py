"""Geometry of the compiled kernels (numba): lines of sight and walls.

Scalar twins of ``world.medium``: the same expressions in the same order, so the
kernels decide every line of sight, wall contact and wall sensing bit for bit as the
reference. Walls are 2D capsules: the points within ``half`` (half the thickness) of
the segment ``a -> b`` (``walls[w] = ax, ay, bx, by``).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

# A box test skips a wall only when its bounding box is farther than ``reach`` by
# more than any rounding of the exact distance could close: never a changed answer.
_SLACK_REL, _SLACK_ABS = 1e-9, 1e-6


@nb.njit(cache=True, error_model="numpy")
def _cell_of(x, x0, cell, nx):
    return min(max(int((x - x0) / cell), 0), nx - 1)


@nb.njit(cache=True, error_model="numpy")
def centre_distance(pos, lo, hi, obs, m, dim):
    """Distance from obstacle centre obs[m] to the segment pos[lo] -> pos[hi], in
    ``world.medium.segment_distance``'s expressions (unrolled in 2D)."""
    if dim == 2:
        abx = pos[hi, 0] - pos[lo, 0]
        aby = pos[hi, 1] - pos[lo, 1]
        den = abx * abx + aby * aby
        num = (obs[m, 0] - pos[lo, 0]) * abx + (obs[m, 1] - pos[lo, 1]) * aby
        q = num / den if den > 0.0 else 0.0
        q = min(max(q, 0.0), 1.0)
        ex = (pos[lo, 0] + q * abx) - obs[m, 0]
        ey = (pos[lo, 1] + q * aby) - obs[m, 1]
        return math.sqrt(ex * ex + ey * ey)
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
    return math.sqrt(d2)


@nb.njit(cache=True, error_model="numpy")
def segment_cells(pos, lo, hi, reach, ometa):
    """The box of segment pos[lo] -> pos[hi] (``x_lo, x_hi, y_lo, y_hi``) and the cells
    of the grid of ``ometa`` (``obstacle_grids``) within ``reach`` of it (``gx0, gx1,
    gy0, gy1``, inclusive)."""
    x_lo = min(pos[lo, 0], pos[hi, 0])
    x_hi = max(pos[lo, 0], pos[hi, 0])
    y_lo = min(pos[lo, 1], pos[hi, 1])
    y_hi = max(pos[lo, 1], pos[hi, 1])
    onx = int(ometa[3])
    ony = int(ometa[4])
    return (x_lo, x_hi, y_lo, y_hi,
            _cell_of(x_lo - reach, ometa[0], ometa[2], onx),
            _cell_of(x_hi + reach, ometa[0], ometa[2], onx),
            _cell_of(y_lo - reach, ometa[1], ometa[2], ony),
            _cell_of(y_hi + reach, ometa[1], ometa[2], ony))


@nb.njit(cache=True, error_model="numpy")
def _blocked(pos, lo, hi, obs, rad, ocells, oitems, ometa, dim):
    """True if an obstacle blocks the segment pos[lo] -> pos[hi] (lo < hi): the distance
    from its centre to the segment is below its radius (``world.medium``'s expressions).

    Scans the cells of the static grid of centres (``obstacle_grids``) that hold a
    centre within the largest radius of the segment's bounding box: every obstacle that
    can block it.
    """
    reach = ometa[6] * (1.0 + _SLACK_REL) + _SLACK_ABS
    x_lo, x_hi, y_lo, y_hi, gx0, gx1, gy0, gy1 = segment_cells(pos, lo, hi, reach, ometa)
    onx = int(ometa[3])
    for gy in range(gy0, gy1 + 1):
        for gx in range(gx0, gx1 + 1):
            c = gy * onx + gx
            for s in range(ocells[c], ocells[c + 1]):
                m = oitems[s]
                if dim == 2:
                    lim = rad[m] * (1.0 + _SLACK_REL) + _SLACK_ABS
                    if (obs[m, 0] < x_lo - lim or obs[m, 0] > x_hi + lim
                            or obs[m, 1] < y_lo - lim or obs[m, 1] > y_hi + lim):
                        continue  # farther than its radius from the segment's box
                if centre_distance(pos, lo, hi, obs, m, dim) < rad[m]:
                    return True
    return False


@nb.njit(cache=True, error_model="numpy")
def box_far(px, py, ax, ay, bx, by, reach):
    """True if point p is surely farther than ``reach`` from segment ab (box test)."""
    dx = max(min(ax, bx) - px, px - max(ax, bx), 0.0)
    dy = max(min(ay, by) - py, py - max(ay, by), 0.0)
    lim = reach * (1.0 + _SLACK_REL) + _SLACK_ABS
    return dx > lim or dy > lim


@nb.njit(cache=True, error_model="numpy")
def nearest_on_segment(ax, ay, bx, by, px, py):
    """The point of segment ab nearest to p, as ``world.medium.nearest_on_segment``."""
    abx = bx - ax
    aby = by - ay
    den = abx * abx + aby * aby
    num = (px - ax) * abx + (py - ay) * aby
    q = num / den if den > 0.0 else 0.0
    q = min(max(q, 0.0), 1.0)
    return ax + q * abx, ay + q * aby


@nb.njit(cache=True, error_model="numpy")
def point_segment_distance(ax, ay, bx, by, px, py):
    """Distance from p to segment ab, as ``world.medium.segment_distance``."""
    cx, cy = nearest_on_segment(ax, ay, bx, by, px, py)
    ex = cx - px
    ey = cy - py
    return math.sqrt(ex * ex + ey * ey)


@nb.njit(cache=True, error_model="numpy")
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
    abx = bx - ax
    aby = by - ay
    c1 = abx * (py - ay) - aby * (px - ax)  # the cross products of _side, kept
    c2 = abx * (qy - ay) - aby * (qx - ax)
    # both ends beyond the thickness on one side of the wall's line: the segment cannot
    # reach the capsule (the capsule lies within half of that line), whatever rounding
    far2 = lim * lim * (abx * abx + aby * aby) * (1.0 + _SLACK_REL) + _SLACK_ABS
    if ((c1 > 0.0 and c2 > 0.0) or (c1 < 0.0 and c2 < 0.0)) and (
            c1 * c1 > far2 and c2 * c2 > far2):
        return False
    s1 = 1 if c1 > 0.0 else (-1 if c1 < 0.0 else 0)
    s2 = 1 if c2 > 0.0 else (-1 if c2 < 0.0 else 0)
    s3 = _side(qx - px, qy - py, ax - px, ay - py)
    s4 = _side(qx - px, qy - py, bx - px, by - py)
    if s1 * s2 < 0 and s3 * s4 < 0:
        return True
    d = point_segment_distance(ax, ay, bx, by, px, py)
    d = min(d, point_segment_distance(ax, ay, bx, by, qx, qy))
    d = min(d, point_segment_distance(px, py, qx, qy, ax, ay))
    d = min(d, point_segment_distance(px, py, qx, qy, bx, by))
    return d < half


def wall_grids(walls: np.ndarray, half: np.ndarray, cell: float, expand: float):
    """Static cell lists of walls for B environments: each cell lists, ascending, every
    wall whose capsule comes within ``expand`` of the cell (box test, with slack).

    walls ``(B, W, 4)``; half ``(B, W)``; cell: units (grown so a side has at most 512
    cells); expand: the farthest any query reaches beyond a wall's thickness (sensing,
    collisions after a move, lines of sight from the lower-index robot). Returns
    ``(cells (B, C+1) int64, items (B, K) int64, meta (B, 6) float64)``, meta
    ``[x0, y0, cell, nx, ny, expand]``.
    """
    b, w = half.shape
    lim = expand * (1.0 + _SLACK_REL) + _SLACK_ABS
    metas, starts, lists = [], [], []
    for e in range(b):
        if w == 0:
            metas.append((0.0, 0.0, cell, 1, 1, expand))
            starts.append(np.zeros(2, np.int64))
            lists.append(np.zeros(0, np.int64))
            continue
        lo_x = np.minimum(walls[e, :, 0], walls[e, :, 2]) - half[e] - lim
        hi_x = np.maximum(walls[e, :, 0], walls[e, :, 2]) + half[e] + lim
        lo_y = np.minimum(walls[e, :, 1], walls[e, :, 3]) - half[e] - lim
        hi_y = np.maximum(walls[e, :, 1], walls[e, :, 3]) + half[e] + lim
        x0, y0 = float(lo_x.min()), float(lo_y.min())
        c = max(cell, float(hi_x.max() - x0) / 512.0, float(hi_y.max() - y0) / 512.0)
        nx = int((hi_x.max() - x0) / c) + 1
        ny = int((hi_y.max() - y0) / c) + 1
        members = [[] for _ in range(nx * ny)]
        for k in range(w):  # ascending: every cell's list is sorted
            for gy in range(min(max(int((lo_y[k] - y0) / c), 0), ny - 1),
                            min(max(int((hi_y[k] - y0) / c), 0), ny - 1) + 1):
                for gx in range(min(max(int((lo_x[k] - x0) / c), 0), nx - 1),
                                min(max(int((hi_x[k] - x0) / c), 0), nx - 1) + 1):
                    members[gy * nx + gx].append(k)
        start = np.zeros(nx * ny + 1, np.int64)
        start[1:] = np.cumsum([len(m) for m in members])
        lists.append(np.array([k for m in members for k in m], np.int64))
        metas.append((x0, y0, c, nx, ny, expand))
        starts.append(start)
    width = max(len(s) for s in starts)
    cells = np.zeros((b, width), np.int64)
    items = np.zeros((b, max(1, max(len(x) for x in lists))), np.int64)
    for e in range(b):
        cells[e, :len(starts[e])] = starts[e]
        cells[e, len(starts[e]):] = starts[e][-1]
        items[e, :len(lists[e])] = lists[e]
    return cells, items, np.array(metas, dtype=np.float64)


