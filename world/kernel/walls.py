"""Each robot's walls (numba): the near lists the compiled kernels sense, hit and
test lines of sight against.

A near list holds, ascending, every wall within a reach beyond its thickness of the
robot, with the axis point nearest to it (``world.medium.wall_points``' expressions,
reused as they are by the sensing). Candidates come from the static cell lists of
``world.kernel.geometry.wall_grids``.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from world.kernel.geometry import _cell_of, box_far, nearest_on_segment


@nb.njit(cache=True, error_model="numpy")
def _wall_candidates(px, py, nwall, wcells, witems, wmeta, wgrid, wbuf):
    """Fill ``wbuf`` with the walls to test for a robot at p, ascending; their count."""
    if not wgrid:
        for w in range(nwall):
            wbuf[w] = w
        return nwall
    c = (_cell_of(py, wmeta[1], wmeta[2], int(wmeta[4])) * int(wmeta[3])
         + _cell_of(px, wmeta[0], wmeta[2], int(wmeta[3])))
    cnt = 0
    for s in range(wcells[c], wcells[c + 1]):
        wbuf[cnt] = witems[s]
        cnt += 1
    return cnt


@nb.njit(cache=True, error_model="numpy")
def _near_walls(p, n, wseg, whalf, wcells, witems, wmeta, wgrid, reach, cnt, items, near):
    """Each robot's walls within ``reach`` beyond their thickness, ascending:
    ``cnt (N,)``, ``items (N, K)``, and the nearest axis point of each, ``near (N, K, 2)``
    (``world.medium.wall_points``' expressions: the sensing reuses them as they are). A
    wall that can block a sight line from robot i of at most ``reach``, be sensed by it
    or hit after its move lies within that reach of it."""
    nwall = wseg.shape[0]
    buf = np.empty(max(nwall, 1), np.int64)
    for i in range(n):
        c = _wall_candidates(p[i, 0], p[i, 1], nwall, wcells, witems, wmeta, wgrid, buf)
        k = 0
        for t in range(c):
            w = buf[t]
            lim = (reach + whalf[w]) * (1.0 + 1e-9) + 1e-6
            if box_far(p[i, 0], p[i, 1], wseg[w, 0], wseg[w, 1], wseg[w, 2], wseg[w, 3], lim):
                continue
            cx, cy = nearest_on_segment(wseg[w, 0], wseg[w, 1], wseg[w, 2], wseg[w, 3],
                                        p[i, 0], p[i, 1])
            ex = cx - p[i, 0]
            ey = cy - p[i, 1]
            if ex * ex + ey * ey <= lim * lim * (1.0 + 1e-9):  # a superset: no sqrt needed
                items[i, k] = w
                near[i, k, 0] = cx
                near[i, k, 1] = cy
                k += 1
        cnt[i] = k


@nb.njit(cache=True, error_model="numpy")
def _near_width(wcells, nwall, wgrid):
    """Room for one robot's near list: its cell's list is at most the longest one."""
    if not wgrid:
        return max(nwall, 1)
    k = 1
    for c in range(wcells.shape[0] - 1):
        k = max(k, wcells[c + 1] - wcells[c])
    return k
