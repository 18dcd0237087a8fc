"""Compiled hot loop of the batch engine (numba): medium + controller + body in one pass.

``fused_step`` does, for B environments x N robots, exactly what the reference path
does with ``world.medium`` (who perceives whom), ``agents.mind.control`` (the force
law) and ``world.body`` (integration, collisions, goal): same sets, same summation
order (robots by ascending id, obstacles by ascending index, then the goal), same
expressions, so the results are bit-identical (tests/test_kernel_equivalence.py).

Cost grows with neighbours, not N^2: robots are binned into a uniform grid (cell >=
the largest interaction range) each step, obstacles into a static grid per
environment; each robot scans the 3 x 3 cells around it (x, y; z is checked by
distance). Swarms of at most ``BRUTE_FORCE_MAX`` robots skip the robot grid and take
every squared distance in one contiguous pass, which LLVM vectorizes. With one genome
for the whole swarm and no sensor noise (offline evolution), a pair's distance, line of
sight and force magnitude are computed once and reused from the other side. Lines of
sight are reused across steps while their certificate holds (``world.kernel_sight``).

No fastmath: contraction into FMA would change the last bit.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from world.kernel_geometry import (  # noqa: F401  (wall_grids: part of this API)
    _blocked,
    _cell_of,
    box_far,
    nearest_on_segment,
    point_segment_distance,
    wall_blocks,
    wall_grids,
)
from world.kernel_grids import (  # noqa: F401  (obstacle_grids: part of this API)
    _find,
    _homogeneous,
    _insertion_sort,
    build_grid,
    grid_shape,
    obstacle_grids,
)
from world.kernel_laws import (  # noqa: F401  (key, uniform1: part of this API)
    goal_robot,
    key,
    law_block,
    obstacle_robot,
    robot_robot,
    uniform1,
)
from world.kernel_sight import _walls_between, sight_blocked
from world.kernel_walls import _near_walls, _near_width

BRUTE_FORCE_MAX = 64

# ----------------------------------------------------------------------------- step
SQRT3 = math.sqrt(3.0)
SQRT2 = math.sqrt(2.0)
P_SENSOR_ROBOT, P_SENSOR_OBSTACLE, P_SENSOR_GOAL, P_ACTUATION = 4, 14, 15, 5
# r2 > r^2 (1 + 1e-9) implies sqrt(r2) > r exactly: skip the sqrt of far pairs.
_PREFILTER = 1.0 + 1e-9


@nb.njit(cache=True, error_model="numpy")
def _noise_factor(seed, robot, tick, purpose, extra, sigma):
    u = uniform1(key(seed, robot, tick, purpose, extra), 1)
    return 1.0 + sigma * SQRT3 * (2.0 * u - 1.0)


@nb.njit(cache=True, parallel=True, error_model="numpy")
def fused_step(
    pos, vel, active, goal, genomes, spin, was_inside, seeds, tick,
    obs, rad, ocells, oitems, ometa, wseg, whalf, wcells, witems, wmeta, ncells, nitems,
    nmeta, law, square, desired, sensor_range, conn_range, occlusion,
    margin, safety, vmax, dt, mass, robot_radius, reach,
    walls, wall_low, wall_high, noise_sensor, noise_act,
    out_pos, out_vel, out_inside, out_hit, out_at_goal, out_dist_nbrs, out_lcc,
    out_vis_count, out_vis_ids, sight_state, sight_margin2, sight_at, sight_cap,
    goal_model=0,
):
    """One step of B environments; see the module docstring.

    Inputs: pos, vel ``(B, N, D)``; active ``(B, N)`` bool; goal ``(B, N, D)`` each robot's
    current goal; genomes ``(B, N, 13)`` (padded); spin ``(B, N)`` int8; was_inside
    ``(B, N)`` bool (inside an obstacle after the previous move); seeds ``(B,)`` int64;
    obs ``(B, M, D)``, rad ``(B, M)``; ocells/oitems/ometa: static obstacle grids
    (:func:`obstacle_grids`) whose cell is >= max(radius + margin, radius + robot_radius +
    vmax dt); wseg ``(B, W, 4)`` drawn walls (2D: ax, ay, bx, by) with half thicknesses
    whalf ``(B, W)``, sensed and hit as obstacles ``M + w`` (``world.medium``), found
    through two static cell lists of :func:`wall_grids`: ``wcells/witems/wmeta`` built
    for lines of sight (expand >= the sensor range), ``ncells/nitems/nmeta`` for sensing
    and collisions (expand >= max(margin, robot_radius + vmax dt));
    wall_low/high ``(D,)`` (y, z kept inside when walls).
    Outputs (written): out_pos/out_vel ``(B, N, D)``; out_inside/out_hit/out_at_goal
    ``(B, N)``; out_dist_nbrs ``(B, N)`` robots within conn_range (active pairs);
    out_lcc ``(B,)`` largest connected component of active robots; out_vis_count
    ``(B, N)`` and out_vis_ids ``(B, N, K)`` visible robots (ids ascending, first K).
    sight_*: the line-of-sight certificates of ``world.kernel_sight`` (``sight_cache``;
    used when occlusion is on and ``sight_state`` is ``(B, N, N)``), updated.
    goal_model: 0 particle (default), 1 constant pull, 2 true distance (``agents.laws``).
    """
    nb_env, n, dim = pos.shape
    kout = out_vis_ids.shape[2]
    fri = 3 * law_block(law)  # the friction allele follows the three blocks
    reach_cell = max(sensor_range, conn_range)
    pre2 = reach_cell * reach_cell * _PREFILTER
    noisy = noise_sensor > 0.0
    nobs = obs.shape[1]
    nwall = wseg.shape[1]
    for b in nb.prange(nb_env):
        p = pos[b]
        seed = seeds[b]
        buf = np.empty(max(n, 1), np.int64)
        obuf = np.empty(max(oitems.shape[1], 1), np.int64)
        parent = np.arange(n)
        # Brute force: coordinates in contiguous columns, so the distance pass over all
        # robots is a straight loop LLVM vectorizes (the same operations per element).
        nb_col = n if n <= BRUTE_FORCE_MAX else 1
        px = np.empty(nb_col)
        py = np.empty(nb_col)
        pz = np.zeros(nb_col)
        d2 = np.empty(nb_col)
        if n <= BRUTE_FORCE_MAX:
            for j in range(n):
                px[j] = p[j, 0]
                py[j] = p[j, 1]
                if dim == 3:
                    pz[j] = p[j, 2]
        x0, y0, cell, nx, ny = grid_shape(p, n, reach_cell)
        if n > BRUTE_FORCE_MAX:
            cstart = np.empty(nx * ny + 1, np.int64)
            citems = np.empty(n, np.int64)
            build_grid(p, n, cell, x0, y0, nx, ny, cstart, citems)
        else:
            cstart = np.empty(1, np.int64)
            citems = np.empty(1, np.int64)
        ox0 = ometa[b, 0]
        oy0 = ometa[b, 1]
        ocell = ometa[b, 2]
        onx = int(ometa[b, 3])
        ony = int(ometa[b, 4])
        # Walls: each robot's near list holds every wall within reach of its sensing, of
        # a collision after its move and, with occlusion, of a line of sight; found in
        # the cell lists of the short grid (``ncells``) or, with occlusion, the long one
        # (``wcells``). A grid built for less than that reach is not used: all walls are.
        certify = occlusion and sight_state.shape[1] == n
        wreach = max(margin, robot_radius + vmax * dt)
        gcells, gitems, gmeta = ncells[b], nitems[b], nmeta[b]
        if occlusion:
            wreach = max(wreach, sensor_range)
            gcells, gitems, gmeta = wcells[b], witems[b], wmeta[b]
        wgrid = gmeta[5] >= wreach
        wcnt_all = np.zeros(n, np.int64)
        wk = _near_width(gcells, nwall, wgrid)
        wnear = np.empty((n, wk), np.int64)
        wpoint = np.empty((n, wk, 2))
        if nwall > 0:
            _near_walls(p, n, wseg[b], whalf[b], gcells, gitems, gmeta, wgrid, wreach,
                        wcnt_all, wnear, wpoint)
        sst = sight_state[b]
        sm2 = sight_margin2[b]
        sat = sight_at[b]
        # a step moves a robot at most this far: walls beyond reach + travel cannot be hit
        travel = vmax * dt * (1.0 + 1e-9) + 1e-9
        occ = ocells[b]
        oit = oitems[b]
        obs_b = obs[b]  # views made once per environment, not once per pair
        rad_b = rad[b]
        meta_b = ometa[b]
        wseg_b = wseg[b]
        whalf_b = whalf[b]
        # Pair cache: with one genome for the whole swarm and no sensor noise, the pair
        # (j, i) has the same distance, line of sight and force magnitude as (i, j)
        # (a - b == -(b - a) exactly), so the second visit reuses the first one's sqrt,
        # occlusion test and pow. Every robot still sums in ascending id order.
        cached = n <= BRUTE_FORCE_MAX and not noisy and _homogeneous(genomes[b], n)
        if cached:
            cstate = np.zeros((n, n), np.int8)
            cdist = np.empty((n, n))
            cforce = np.empty((n, n))
        else:
            cstate = np.zeros((1, 1), np.int8)
            cdist = np.empty((1, 1))
            cforce = np.empty((1, 1))
        for i in range(n):
            g = genomes[b, i]
            cnt = 0
            brute = n <= BRUTE_FORCE_MAX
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
                # the others within reach, ascending, without a branch per robot (far
                # pairs stay out of reach from j too: the squares are equal)
                for j in range(n):
                    buf[cnt] = j
                    cnt += (j != i) & (not (d2[j] > pre2))
            else:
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
            f0 = 0.0
            f1 = 0.0
            f2 = 0.0
            nvis = 0
            ndist = 0
            for t in range(cnt):
                j = buf[t]
                e0 = p[j, 0] - p[i, 0]
                e1 = p[j, 1] - p[i, 1]
                e2 = 0.0
                if dim == 3:
                    e2 = p[j, 2] - p[i, 2]
                if cached and j < i:
                    # state of the pair seen from j: 0 out of reach, 1 not visible,
                    # 2 visible without force (coincident), 3 visible with cforce
                    st = cstate[j, i]
                    if st == 0:
                        continue
                    if active[b, i] and active[b, j] and cdist[j, i] <= conn_range:
                        ndist += 1
                    if st == 1:
                        continue
                    if nvis < kout:
                        out_vis_ids[b, i, nvis] = j
                    nvis += 1
                    if st == 3:
                        s = cforce[j, i]
                        f0 = f0 - s * e0
                        f1 = f1 - s * e1
                        f2 = f2 - s * e2
                    continue
                if brute:
                    r2 = d2[j]
                else:
                    r2 = e0 * e0 + e1 * e1
                    if dim == 3:
                        r2 = r2 + e2 * e2
                if r2 > pre2:
                    continue  # cstate stays 0
                r = math.sqrt(r2)
                if cached:
                    cdist[i, j] = r
                    cstate[i, j] = 1
                if active[b, i] and active[b, j] and r <= conn_range:
                    ndist += 1
                    if i < j:
                        ri = _find(parent, i)
                        rj = _find(parent, j)
                        if ri != rj:
                            parent[max(ri, rj)] = min(ri, rj)
                if not (r <= sensor_range):
                    continue
                if occlusion and (
                        sight_blocked(p, min(i, j), max(i, j), obs_b, rad_b, occ, oit, meta_b,
                                      wseg_b, whalf_b, wcnt_all, wnear, wreach, sst, sm2,
                                      sat, sight_cap) if certify else (
                        (nobs > 0 and _blocked(p, min(i, j), max(i, j), obs_b, rad_b, occ, oit,
                                               meta_b, dim))
                        or (nwall > 0 and _walls_between(p, min(i, j), max(i, j), wseg_b,
                                                         whalf_b, wcnt_all, wnear)))):
                    continue
                if nvis < kout:
                    out_vis_ids[b, i, nvis] = j
                nvis += 1
                if cached:
                    cstate[i, j] = 2
                rn = r
                if noisy:
                    fac = _noise_factor(seed, i, tick, P_SENSOR_ROBOT, j, noise_sensor)
                    e0 = e0 * fac
                    e1 = e1 * fac
                    e2 = e2 * fac
                    rn2 = e0 * e0 + e1 * e1
                    if dim == 3:
                        rn2 = rn2 + e2 * e2
                    rn = math.sqrt(rn2)
                if rn > 0.0:
                    want = desired
                    if square and spin[b, j] == spin[b, i]:
                        want = SQRT2 * desired
                    s = robot_robot(law, g, rn, want) * (1.0 / rn)
                    if cached:
                        cforce[i, j] = s
                        cstate[i, j] = 3
                    f0 = f0 - s * e0
                    f1 = f1 - s * e1
                    f2 = f2 - s * e2
            out_vis_count[b, i] = nvis
            out_dist_nbrs[b, i] = ndist
            # obstacles: candidates from the static grid, ascending index
            ocnt = 0
            cx = _cell_of(p[i, 0], ox0, ocell, onx)
            cy = _cell_of(p[i, 1], oy0, ocell, ony)
            for gy in range(max(cy - 1, 0), min(cy + 2, ony)):
                for gx in range(max(cx - 1, 0), min(cx + 2, onx)):
                    c = gy * onx + gx
                    for s in range(occ[c], occ[c + 1]):
                        obuf[ocnt] = oit[s]
                        ocnt += 1
            if ocnt > 1:
                _insertion_sort(obuf, ocnt)
            for t in range(ocnt):
                m = obuf[t]
                e0 = obs[b, m, 0] - p[i, 0]
                e1 = obs[b, m, 1] - p[i, 1]
                e2 = 0.0
                r2 = e0 * e0 + e1 * e1
                if dim == 3:
                    e2 = obs[b, m, 2] - p[i, 2]
                    r2 = r2 + e2 * e2
                sense = rad[b, m] + margin
                if r2 > sense * sense * _PREFILTER:
                    continue
                rn = math.sqrt(r2)
                if not (rn <= sense):
                    continue
                if noisy:
                    fac = _noise_factor(seed, i, tick, P_SENSOR_OBSTACLE, m, noise_sensor)
                    e0 = e0 * fac
                    e1 = e1 * fac
                    e2 = e2 * fac
                    rn2 = e0 * e0 + e1 * e1
                    if dim == 3:
                        rn2 = rn2 + e2 * e2
                    rn = math.sqrt(rn2)
                if rn > 0.0:
                    inner = rad[b, m] + 10.0 if safety else 0.0
                    s = obstacle_robot(law, g, rn, sense, inner) * (1.0 / rn)
                    f0 = f0 - s * e0
                    f1 = f1 - s * e1
                    f2 = f2 - s * e2
            # walls: obstacles M + w of radius half at the nearest axis point
            wcnt = wcnt_all[i]
            for t in range(wcnt):
                w = wnear[i, t]
                sense = whalf[b, w] + margin
                e0 = wpoint[i, t, 0] - p[i, 0]  # the nearest axis point, from the near list
                e1 = wpoint[i, t, 1] - p[i, 1]
                r2 = e0 * e0 + e1 * e1
                if r2 > sense * sense * _PREFILTER:
                    continue
                rn = math.sqrt(r2)
                if not (rn <= sense):
                    continue
                if noisy:
                    fac = _noise_factor(seed, i, tick, P_SENSOR_OBSTACLE, nobs + w, noise_sensor)
                    e0 = e0 * fac
                    e1 = e1 * fac
                    rn = math.sqrt(e0 * e0 + e1 * e1)
                if rn > 0.0:
                    inner = whalf[b, w] + 10.0 if safety else 0.0
                    s = obstacle_robot(law, g, rn, sense, inner) * (1.0 / rn)
                    f0 = f0 - s * e0
                    f1 = f1 - s * e1
            # goal
            e0 = goal[b, i, 0] - p[i, 0]
            e1 = goal[b, i, 1] - p[i, 1]
            e2 = goal[b, i, 2] - p[i, 2] if dim == 3 else 0.0
            if noisy:
                fac = _noise_factor(seed, i, tick, P_SENSOR_GOAL, 0, noise_sensor)
                e0 = e0 * fac
                e1 = e1 * fac
                e2 = e2 * fac
            rn2 = e0 * e0 + e1 * e1
            if dim == 3:
                rn2 = rn2 + e2 * e2
            rn = math.sqrt(rn2)
            if rn > 0.0:
                s = goal_robot(law, g, rn, desired, goal_model) * (1.0 / rn)
                f0 = f0 - s * e0
                f1 = f1 - s * e1
                f2 = f2 - s * e2
            # controller (Fig 3.4)
            fr = g[fri]
            v0 = (1.0 - fr) * vel[b, i, 0]
            v1 = (1.0 - fr) * vel[b, i, 1]
            v2 = (1.0 - fr) * vel[b, i, 2] if dim == 3 else 0.0
            v0 = v0 + dt * f0 / mass
            v1 = v1 + dt * f1 / mass
            sp2 = v0 * v0 + v1 * v1
            if dim == 3:
                v2 = v2 + dt * f2 / mass
                sp2 = sp2 + v2 * v2
            speed = math.sqrt(sp2)
            if speed > vmax:
                v0 = v0 * vmax / speed
                v1 = v1 * vmax / speed
                v2 = v2 * vmax / speed
            if not active[b, i]:
                v0 = 0.0
                v1 = 0.0
                v2 = 0.0
            # body (world.body.move): actuation noise, speed limit, walls
            if noise_act > 0.0:
                ka = key(seed, i, tick, P_ACTUATION, 0)
                v0 = v0 + noise_act * vmax * SQRT3 * (2.0 * uniform1(ka, 1) - 1.0)
                v1 = v1 + noise_act * vmax * SQRT3 * (2.0 * uniform1(ka, 2) - 1.0)
                if dim == 3:
                    v2 = v2 + noise_act * vmax * SQRT3 * (2.0 * uniform1(ka, 3) - 1.0)
            sp2 = v0 * v0 + v1 * v1
            if dim == 3:
                sp2 = sp2 + v2 * v2
            speed = math.sqrt(sp2)
            if speed > vmax:
                v0 = v0 * vmax / speed
                v1 = v1 * vmax / speed
                v2 = v2 * vmax / speed
            q0 = p[i, 0] + v0 * dt
            q1 = p[i, 1] + v1 * dt
            q2 = p[i, 2] + v2 * dt if dim == 3 else 0.0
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
            out_vel[b, i, 0] = v0
            out_vel[b, i, 1] = v1
            out_pos[b, i, 0] = q0
            out_pos[b, i, 1] = q1
            if dim == 3:
                out_vel[b, i, 2] = v2
                out_pos[b, i, 2] = q2
            # collisions and goal on the new position; the candidates of the old position
            # cover it because the grid cell is >= max radius + robot radius + vmax dt
            inside = False
            for t in range(ocnt):
                m = obuf[t]
                e0 = q0 - obs[b, m, 0]
                e1 = q1 - obs[b, m, 1]
                r2 = e0 * e0 + e1 * e1
                if dim == 3:
                    e2 = q2 - obs[b, m, 2]
                    r2 = r2 + e2 * e2
                reach_m = rad[b, m] + robot_radius
                if r2 > reach_m * reach_m * _PREFILTER:
                    continue  # sqrt(r2) > reach_m for sure
                if math.sqrt(r2) < reach_m:
                    inside = True
            for t in range(wcnt):
                w = wnear[i, t]
                reach_w = whalf[b, w] + robot_radius
                e0 = wpoint[i, t, 0] - p[i, 0]
                e1 = wpoint[i, t, 1] - p[i, 1]
                far_w = (reach_w + travel) * (1.0 + 1e-9) + 1e-9
                if inside or e0 * e0 + e1 * e1 > far_w * far_w:
                    continue  # farther than reach + one step's travel before the move
                ax = wseg[b, w, 0]
                ay = wseg[b, w, 1]
                bx = wseg[b, w, 2]
                by = wseg[b, w, 3]
                if point_segment_distance(ax, ay, bx, by, q0, q1) < reach_w:
                    inside = True
            out_inside[b, i] = inside
            out_hit[b, i] = inside and not was_inside[b, i]
            e0 = goal[b, i, 0] - q0
            e1 = goal[b, i, 1] - q1
            r2 = e0 * e0 + e1 * e1
            if dim == 3:
                e2 = goal[b, i, 2] - q2
                r2 = r2 + e2 * e2
            out_at_goal[b, i] = math.sqrt(r2) <= reach
        # largest connected component among active robots
        sizes = np.zeros(n, np.int64)
        best = 0
        for i in range(n):
            if active[b, i]:
                root = _find(parent, i)
                sizes[root] += 1
                if sizes[root] > best:
                    best = sizes[root]
        out_lcc[b] = best


@nb.njit(cache=True, error_model="numpy")
def visibility(pos, obs, rad, ocells, oitems, ometa, rng, occlusion, wseg, whalf, wcells,
               witems, wmeta, sight_state, sight_margin2, sight_at, sight_cap):
    """Who perceives whom in one environment: ``(N, N)`` bool, as ``world.medium``.

    pos ``(N, D)``; obs ``(M, D)``; rad ``(M,)``; the static grid of
    :func:`obstacle_grids` for this environment (``ocells (C+1,)``, ``oitems (M,)``,
    ``ometa (7,)``); walls ``wseg (W, 4)``, ``whalf (W,)`` with this environment's
    :func:`wall_grids` (``wcells, witems, wmeta``); sight_*: the line-of-sight
    certificates of ``world.kernel_sight`` for this environment (used when ``sight_state``
    is ``(N, N)``; a certificate is geometry, so one set serves every range). Pairs are
    tested once (i < j) and mirrored.
    """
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
                    sight_blocked(pos, i, j, obs, rad, ocells, oitems, ometa, wseg, whalf,
                                  wcnt, wnear, rng, sight_state, sight_margin2, sight_at,
                                  sight_cap) if certify else (
                    _blocked(pos, i, j, obs, rad, ocells, oitems, ometa, dim)
                    or (nwall > 0 and _walls_between(pos, i, j, wseg, whalf, wcnt, wnear)))):
                continue
            vis[i, j] = True
            vis[j, i] = True
    return vis


@nb.njit(cache=True, error_model="numpy")
def visibility_batch(pos, obs, rad, ocells, oitems, ometa, rng, occlusion, live, wseg,
                     whalf, wcells, witems, wmeta, sight_state, sight_margin2, sight_at,
                     sight_cap):
    """:func:`visibility` for B environments in one call: ``(B, N, N)`` bool.

    pos ``(B, N, D)``; obs ``(B, M, D)``; rad ``(B, M)``; the stacked grids of
    :func:`obstacle_grids`; live ``(B,)``: environments to compute (others all False);
    walls ``wseg (B, W, 4)``, ``whalf (B, W)`` and their stacked :func:`wall_grids`;
    sight_*: ``(B, ...)`` certificates (``world.kernel_sight.sight_cache``).
    """
    b, n, _ = pos.shape
    out = np.zeros((b, n, n), np.bool_)
    for e in range(b):
        if live[e]:
            out[e] = visibility(pos[e], obs[e], rad[e], ocells[e], oitems[e], ometa[e], rng,
                                occlusion, wseg[e], whalf[e], wcells[e], witems[e], wmeta[e],
                                sight_state[e], sight_margin2[e], sight_at[e], sight_cap)
    return out
