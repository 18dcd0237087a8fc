"""Whom one robot considers in the compiled step: the robots within reach (a brute
pass for small swarms, else a cell grid), the obstacles of its 3 x 3 cells, the walls
near it, and the reaches those searches use.

Inlined into the steps (``inline="always"``): the pairs come in ascending id, the order
the reference sums in.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from world.kernel.geometry import _cell_of
from world.kernel.grids import _sort_by_id, build_grid, grid_shape
from world.kernel.walls import _near_walls, _near_width

# r2 > r^2 (1 + 1e-9) implies sqrt(r2) > r exactly: skip the sqrt of far pairs; and
# r2 <= r^2 (1 - 1e-9) implies sqrt(r2) < r (r >= 0): skip it for near ones.
_PREFILTER = 1.0 + 1e-9
_UNDER = 1.0 - 1e-9


@nb.njit(cache=True, inline="always", error_model="numpy")
def later_robots(i, n, brute, cols, dim, pre2, p, rgrid, buf, rbuf):
    """The robots ``j > i`` within ``sqrt(pre2)`` of robot ``i``, ascending, into
    ``buf``, their squared distances into ``rbuf``; how many.

    brute (n <= BRUTE_FORCE_MAX): from the squared distances of one contiguous pass over
    the columns ``cols`` (px, py, pz, d2 ``(N,)``; LLVM vectorizes it); else the 3 x 3
    cells of the robot grid around ``i`` (``rgrid``: x0, y0, cell, nx, ny, start, items),
    sorted. The far pairs are dropped without a branch per robot.
    """
    px, py, pz, d2 = cols
    cnt = 0
    if brute:
        # over t = j - i - 1 from 0: indices LLVM sees are not negative (no wraparound
        # arithmetic per element, contiguous vector loads)
        xi = px[i]
        yi = py[i]
        later = n - i - 1
        for t in range(later):
            dx = px[i + 1 + t] - xi
            dy = py[i + 1 + t] - yi
            d2[t] = dx * dx + dy * dy
        if dim == 3:
            zi = pz[i]
            for t in range(later):
                dz = pz[i + 1 + t] - zi
                d2[t] = d2[t] + dz * dz
        for t in range(later):
            buf[cnt] = i + 1 + t
            rbuf[cnt] = d2[t]
            cnt += not (d2[t] > pre2)
        return cnt
    return grid_robots(i, dim, pre2, p, rgrid, buf, rbuf)


@nb.njit(cache=True, inline="always", error_model="numpy")
def grid_robots(i, dim, pre2, p, rgrid, buf, rbuf):
    """The robots ``j > i`` within ``sqrt(pre2)`` of robot ``i`` in the 3 x 3 cells of
    the robot grid around it (``rgrid``: x0, y0, cell, nx, ny, start, items), ascending,
    into ``buf`` with their squared distances in ``rbuf``; how many."""
    # the 3 x 3 cells hold about three times the robots within reach: keep those first,
    # then sort only them (the same pairs in the same order as sorting all of them)
    x0, y0, cell, nx, ny, cstart, citems = rgrid
    cx = _cell_of(p[i, 0], x0, cell, nx)
    cy = _cell_of(p[i, 1], y0, cell, ny)
    cnt = 0
    for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
        for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
            c = gy * nx + gx
            for s in range(cstart[c], cstart[c + 1]):
                j = citems[s]
                if j > i:
                    e0 = p[j, 0] - p[i, 0]
                    e1 = p[j, 1] - p[i, 1]
                    r2 = e0 * e0 + e1 * e1
                    if dim == 3:
                        e2 = p[j, 2] - p[i, 2]
                        r2 = r2 + e2 * e2
                    buf[cnt] = j
                    rbuf[cnt] = r2
                    cnt += not (r2 > pre2)
    _sort_by_id(buf, rbuf, cnt)
    return cnt


@nb.njit(cache=True, inline="always", error_model="numpy")
def obstacle_hood(x, y, meta, hcells):
    """``(lo, hi)``: the obstacles around ``(x, y)`` are ``hitems[lo:hi]``, ascending
    (:func:`world.kernel.grids.obstacle_hoods`). meta: the environment's ``ometa`` row
    (x0, y0, cell, nx, ny)."""
    onx = int(meta[3])
    c = _cell_of(y, meta[1], meta[2], int(meta[4])) * onx + _cell_of(x, meta[0], meta[2], onx)
    return hcells[c], hcells[c + 1]


@nb.njit(cache=True, inline="always", error_model="numpy")
def reaches(sensor_range, conn_range, margin, robot_radius, vmax, dt, occlusion):
    """(the robot grid's cell, its squared reach x prefilter, the walls' reach, one
    step's travel), units: a robot's near list holds every wall within reach of its
    sensing, of a collision after its move and, with occlusion, of a line of sight; a
    step moves a robot at most ``travel``, so walls beyond reach + travel cannot be hit."""
    reach_cell = max(sensor_range, conn_range)
    wreach = max(margin, robot_radius + vmax * dt)
    if occlusion:
        wreach = max(wreach, sensor_range)
    return (reach_cell, reach_cell * reach_cell * _PREFILTER, wreach,
            vmax * dt * (1.0 + 1e-9) + 1e-9)


@nb.njit(cache=True, inline="always", error_model="numpy")
def robot_columns(p, n, dim, brute):
    """Brute force: the coordinates in contiguous columns ``px, py, pz (N,)`` and room
    for the squared distances ``d2 (N,)``, so the distance pass over all robots is a
    straight loop LLVM vectorizes (the same operations per element); else 1-slot stubs."""
    cols = n if brute else 1
    px = np.empty(cols)
    py = np.empty(cols)
    pz = np.zeros(cols)
    d2 = np.empty(cols)
    if brute:
        for j in range(n):
            px[j] = p[j, 0]
            py[j] = p[j, 1]
            if dim == 3:
                pz[j] = p[j, 2]
    return px, py, pz, d2


@nb.njit(cache=True, inline="always", error_model="numpy")
def robot_grid(p, n, brute, reach):
    """The robots binned into cells of at least ``reach``: (x0, y0, cell, nx, ny, start,
    items) of :func:`world.kernel.grids.build_grid` (stubs when brute force)."""
    x0, y0, cell, nx, ny = grid_shape(p, n, reach)
    if brute:
        return x0, y0, cell, nx, ny, np.empty(1, np.int64), np.empty(1, np.int64)
    cstart = np.empty(nx * ny + 1, np.int64)
    citems = np.empty(n, np.int64)
    build_grid(p, n, cell, x0, y0, nx, ny, cstart, citems)
    return x0, y0, cell, nx, ny, cstart, citems


@nb.njit(cache=True, inline="always", error_model="numpy")
def near_walls(p, n, wseg_b, whalf_b, grid, wreach):
    """Each robot's near list of walls within ``wreach`` (sensing, a collision after its
    move and, with occlusion, a line of sight): counts ``(N,)``, ids ``(N, K)`` and
    nearest axis points ``(N, K, 2)``, found in ``grid`` (cells, items, meta of
    ``wall_grids``), or among all walls if that grid was built for less than the reach."""
    gcells, gitems, gmeta = grid
    nwall = wseg_b.shape[0]
    wgrid = gmeta[5] >= wreach
    wcnt = np.zeros(n, np.int64)
    wk = _near_width(gcells, nwall, wgrid)
    wnear = np.empty((n, wk), np.int64)
    wpoint = np.empty((n, wk, 2))
    if nwall > 0:
        _near_walls(p, n, wseg_b, whalf_b, gcells, gitems, gmeta, wgrid, wreach, wcnt,
                    wnear, wpoint)
    return wcnt, wnear, wpoint
