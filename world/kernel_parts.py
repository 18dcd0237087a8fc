"""The law-free pieces of the fused step (``world.kernels.fused_step``), one robot at a
time: which robots and obstacles it considers, its sensed offsets, its move, its
contacts, and the swarm's largest connected component.

Each piece does, in the same order, what the step did inline, so the step stays equal
bit for bit to the reference path (tests/test_kernel_equivalence.py). Each is called
once per robot or environment and inlined by numba (``inline="always"``): a call that
is not inlined passes every array as a struct of its fields, which cost more than the
work (the step measured several times slower). A call of more than 30 arguments cannot
be inlined (Python passes them as ``*args``), hence the grouped arguments. The geometry
helpers, called from many places, are plain ``@njit`` functions that LLVM inlines: numba's
inlining of those made every cold compile several times longer. No fastmath:
contraction into FMA would change the last bit.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from world.kernel_geometry import _blocked, _cell_of, point_segment_distance
from world.kernel_grids import _sort_by_id, build_grid, grid_shape
from world.kernel_laws import key, uniform1
from world.kernel_sight import _walls_between, sight_blocked
from world.kernel_walls import _near_walls, _near_width

SQRT3 = math.sqrt(3.0)
P_ACTUATION = 5
# r2 > r^2 (1 + 1e-9) implies sqrt(r2) > r exactly: skip the sqrt of far pairs; and
# r2 <= r^2 (1 - 1e-9) implies sqrt(r2) < r (r >= 0): skip it for near ones.
_PREFILTER = 1.0 + 1e-9
_UNDER = 1.0 - 1e-9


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
    ``j`` (tested from the lower id): through the certificates (``world.kernel_sight``)
    or directly. geo, sight: as :func:`world.kernels._robot_forces` groups them."""
    obs_b, rad_b, occ, oit, meta_b, wseg_b, whalf_b, wcnt_all, wnear, wreach, nobs, nwall = geo
    lo, hi = min(i, j), max(i, j)
    if certify:
        sst, sm2, sat, sight_cap = sight
        return sight_blocked(p, lo, hi, obs_b, rad_b, occ, oit, meta_b, wseg_b, whalf_b,
                             wcnt_all, wnear, wreach, sst, sm2, sat, sight_cap)
    return ((nobs > 0 and _blocked(p, lo, hi, obs_b, rad_b, occ, oit, meta_b, dim))
            or (nwall > 0 and _walls_between(p, lo, hi, wseg_b, whalf_b, wcnt_all, wnear)))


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
    (:func:`world.kernel_grids.obstacle_hoods`). meta: the environment's ``ometa`` row
    (x0, y0, cell, nx, ny)."""
    onx = int(meta[3])
    c = _cell_of(y, meta[1], meta[2], int(meta[4])) * onx + _cell_of(x, meta[0], meta[2], onx)
    return hcells[c], hcells[c + 1]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _limit(v0, v1, v2, vmax, dim):
    sp2 = v0 * v0 + v1 * v1
    if dim == 3:
        sp2 = sp2 + v2 * v2
    if vmax >= 0.0 and sp2 <= vmax * vmax * _UNDER:
        return v0, v1, v2  # slower than vmax for sure: no sqrt
    speed = math.sqrt(sp2)
    if speed > vmax:
        v0 = v0 * vmax / speed
        v1 = v1 * vmax / speed
        v2 = v2 * vmax / speed
    return v0, v1, v2


@nb.njit(cache=True, inline="always", error_model="numpy")
def control(f0, f1, f2, u0, u1, u2, fr, dt, mass, vmax, dim, active):
    """The controller (Fig 3.4): the velocity ``u`` damped by friction ``fr``, the force
    ``f`` applied for ``dt``, the speed limited to ``vmax``; zero when inactive."""
    v0 = (1.0 - fr) * u0
    v1 = (1.0 - fr) * u1
    v2 = (1.0 - fr) * u2 if dim == 3 else 0.0
    v0 = v0 + dt * f0 / mass
    v1 = v1 + dt * f1 / mass
    if dim == 3:
        v2 = v2 + dt * f2 / mass
    v0, v1, v2 = _limit(v0, v1, v2, vmax, dim)
    if not active:
        return 0.0, 0.0, 0.0
    return v0, v1, v2


@nb.njit(cache=True, inline="always", error_model="numpy")
def move(v0, v1, v2, x0, x1, x2, seed, i, tick, noise_act, vmax, dt, dim, walls,
         wall_low, wall_high):
    """The body (``world.body.move``): actuation noise, the speed limit, the step, the
    world's walls in y (and z). Returns the new velocity and position."""
    if noise_act > 0.0:
        ka = key(seed, i, tick, P_ACTUATION, 0)
        v0 = v0 + noise_act * vmax * SQRT3 * (2.0 * uniform1(ka, 1) - 1.0)
        v1 = v1 + noise_act * vmax * SQRT3 * (2.0 * uniform1(ka, 2) - 1.0)
        if dim == 3:
            v2 = v2 + noise_act * vmax * SQRT3 * (2.0 * uniform1(ka, 3) - 1.0)
    v0, v1, v2 = _limit(v0, v1, v2, vmax, dim)
    q0 = x0 + v0 * dt
    q1 = x1 + v1 * dt
    q2 = x2 + v2 * dt if dim == 3 else 0.0
    if walls:
        q1, v1 = _inside(q1, v1, wall_low[1], wall_high[1])
        if dim == 3:
            q2, v2 = _inside(q2, v2, wall_low[2], wall_high[2])
    return v0, v1, v2, q0, q1, q2


@nb.njit(cache=True, inline="always", error_model="numpy")
def _inside(q, v, low, high):
    """A coordinate kept within the world's walls ``[low, high]``: stopped at a wall."""
    if q < low:
        return low, 0.0
    if q > high:
        return high, 0.0
    return q, v


@nb.njit(cache=True, inline="always", error_model="numpy")
def inside_after_move(q0, q1, q2, x0, x1, dim, obs_b, rad_b, hood, lo, hi, wseg_b, whalf_b,
                      wnear_i, wpoint_i, wcnt, robot_radius, travel):
    """Whether the robot at its new position ``q`` is inside an obstacle (of the
    candidates of its old position ``x``: the grid cell is >= max radius + robot radius
    + vmax dt) or a wall of its near list."""
    inside = False
    for t in range(lo, hi):
        m = hood[t]
        e0 = q0 - obs_b[m, 0]
        e1 = q1 - obs_b[m, 1]
        r2 = e0 * e0 + e1 * e1
        if dim == 3:
            e2 = q2 - obs_b[m, 2]
            r2 = r2 + e2 * e2
        reach_m = rad_b[m] + robot_radius
        if r2 > reach_m * reach_m * _PREFILTER:
            continue  # sqrt(r2) > reach_m for sure
        if math.sqrt(r2) < reach_m:
            inside = True
    for t in range(wcnt):
        w = wnear_i[t]
        reach_w = whalf_b[w] + robot_radius
        e0 = wpoint_i[t, 0] - x0
        e1 = wpoint_i[t, 1] - x1
        far_w = (reach_w + travel) * (1.0 + 1e-9) + 1e-9
        if inside or e0 * e0 + e1 * e1 > far_w * far_w:
            continue  # farther than reach + one step's travel before the move
        if point_segment_distance(wseg_b[w, 0], wseg_b[w, 1], wseg_b[w, 2], wseg_b[w, 3],
                                  q0, q1) < reach_w:
            inside = True
    return inside


@nb.njit(cache=True, inline="always", error_model="numpy")
def at_goal(q0, q1, q2, g, dim, reach):
    """Whether the new position ``q`` is within ``reach`` of the goal ``g (D,)``."""
    e0 = g[0] - q0
    e1 = g[1] - q1
    r2 = e0 * e0 + e1 * e1
    if dim == 3:
        e2 = g[2] - q2
        r2 = r2 + e2 * e2
    lim = reach * reach
    if r2 > lim * _PREFILTER:
        return False
    if reach >= 0.0 and r2 <= lim * _UNDER:
        return True  # within reach for sure: no sqrt
    return math.sqrt(r2) <= reach


# ----------------------------------------------------------------- per step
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


# ----------------------------------------------------------------- per environment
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
    items) of :func:`world.kernel_grids.build_grid` (stubs when brute force)."""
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


@nb.njit(cache=True, inline="always", error_model="numpy")
def settle(i, q0, q1, q2, v0, v1, v2, dim, out_pos_b, out_vel_b):
    """Write robot ``i``'s new position ``q`` and velocity ``v``."""
    out_vel_b[i, 0] = v0
    out_vel_b[i, 1] = v1
    out_pos_b[i, 0] = q0
    out_pos_b[i, 1] = q1
    if dim == 3:
        out_vel_b[i, 2] = v2
        out_pos_b[i, 2] = q2
