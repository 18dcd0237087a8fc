"""The law-free pieces of the fused step (``world.kernels.fused_step``), one robot at a
time: which robots and obstacles it considers, its sensed offsets, its move, its
contacts, and the swarm's largest connected component.

Each piece does, in the same order, what the step did inline, so the step stays equal
bit for bit to the reference path (tests/test_kernel_equivalence.py). They are plain
``@njit`` functions: LLVM inlines them when the step is linked (numba's own IR inlining
made every cold compile several times longer). No fastmath: contraction into FMA would
change the last bit.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from world.kernel_geometry import _cell_of, point_segment_distance
from world.kernel_grids import _find, _insertion_sort
from world.kernel_laws import key, uniform1

SQRT3 = math.sqrt(3.0)
P_ACTUATION = 5
# r2 > r^2 (1 + 1e-9) implies sqrt(r2) > r exactly: skip the sqrt of far pairs.
_PREFILTER = 1.0 + 1e-9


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
def robot_candidates(i, n, brute, px, py, pz, d2, dim, pre2, p, x0, y0, cell, nx, ny,
                     cstart, citems, buf):
    """The robots robot ``i`` considers, ascending, into ``buf``; how many.

    brute (n <= BRUTE_FORCE_MAX): every robot within ``sqrt(pre2)``, from the squared
    distances ``d2 (N,)`` of one contiguous pass over the columns ``px, py, pz`` (LLVM
    vectorizes it); else the 3 x 3 cells of the robot grid around ``i`` (``cstart``,
    ``citems``), sorted.
    """
    cnt = 0
    if brute:
        xi = px[i]
        yi = py[i]
        for j in range(n):
            dx = px[j] - xi
            dy = py[j] - yi
            d2[j] = dx * dx + dy * dy
        if dim == 3:
            zi = pz[i]
            for j in range(n):
                dz = pz[j] - zi
                d2[j] = d2[j] + dz * dz
        # the others within reach, ascending, without a branch per robot (far pairs stay
        # out of reach from j too: the squares are equal)
        for j in range(n):
            buf[cnt] = j
            cnt += (j != i) & (not (d2[j] > pre2))
        return cnt
    cx = _cell_of(p[i, 0], x0, cell, nx)
    cy = _cell_of(p[i, 1], y0, cell, ny)
    for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
        for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
            c = gy * nx + gx
            for s in range(cstart[c], cstart[c + 1]):
                j = citems[s]
                if j != i:
                    buf[cnt] = j
                    cnt += 1
    _insertion_sort(buf, cnt)
    return cnt


@nb.njit(cache=True, inline="always", error_model="numpy")
def obstacle_candidates(x, y, meta, occ, oit, obuf):
    """The obstacles of the 3 x 3 static cells around ``(x, y)``, ascending index, into
    ``obuf``; how many. meta: the environment's ``ometa`` row (x0, y0, cell, nx, ny)."""
    ocnt = 0
    onx = int(meta[3])
    ony = int(meta[4])
    cx = _cell_of(x, meta[0], meta[2], onx)
    cy = _cell_of(y, meta[1], meta[2], ony)
    for gy in range(max(cy - 1, 0), min(cy + 2, ony)):
        for gx in range(max(cx - 1, 0), min(cx + 2, onx)):
            c = gy * onx + gx
            for s in range(occ[c], occ[c + 1]):
                obuf[ocnt] = oit[s]
                ocnt += 1
    if ocnt > 1:
        _insertion_sort(obuf, ocnt)
    return ocnt


@nb.njit(cache=True, inline="always", error_model="numpy")
def _limit(v0, v1, v2, vmax, dim):
    sp2 = v0 * v0 + v1 * v1
    if dim == 3:
        sp2 = sp2 + v2 * v2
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
        if q1 < wall_low[1]:
            q1 = wall_low[1]
            v1 = 0.0
        elif q1 > wall_high[1]:
            q1 = wall_high[1]
            v1 = 0.0
        if dim == 3:
            if q2 < wall_low[2]:
                q2 = wall_low[2]
                v2 = 0.0
            elif q2 > wall_high[2]:
                q2 = wall_high[2]
                v2 = 0.0
    return v0, v1, v2, q0, q1, q2


@nb.njit(cache=True, inline="always", error_model="numpy")
def inside_after_move(q0, q1, q2, x0, x1, dim, obs_b, rad_b, obuf, ocnt, wseg_b, whalf_b,
                      wnear_i, wpoint_i, wcnt, robot_radius, travel):
    """Whether the robot at its new position ``q`` is inside an obstacle (of the
    candidates of its old position ``x``: the grid cell is >= max radius + robot radius
    + vmax dt) or a wall of its near list."""
    inside = False
    for t in range(ocnt):
        m = obuf[t]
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
    return math.sqrt(r2) <= reach


@nb.njit(cache=True, inline="always", error_model="numpy")
def largest_component(parent, active_b, n):
    """The largest connected component among the active robots (union-find ``parent``)."""
    sizes = np.zeros(n, np.int64)
    best = 0
    for i in range(n):
        if active_b[i]:
            root = _find(parent, i)
            sizes[root] += 1
            if sizes[root] > best:
                best = sizes[root]
    return best
