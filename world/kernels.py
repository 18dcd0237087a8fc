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

No fastmath: contraction into FMA would change the last bit. The step's pieces are in
``world.kernel_parts`` (and, those that call a force law, here).

The step (:func:`fused_step`). Inputs: pos, vel ``(B, N, D)``; active ``(B, N)`` bool;
goal ``(B, N, D)`` each robot's current goal; genomes ``(B, N, 13)`` (padded); spin
``(B, N)`` int8; was_inside ``(B, N)`` bool (inside an obstacle after the previous
move); seeds ``(B,)`` int64;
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

from __future__ import annotations

import math

import numba as nb
import numpy as np

# (noqa: wall_grids, obstacle_grids, key, uniform1 are used from here by the engine and tests)
from world.kernel_geometry import (
    _blocked,
    wall_grids,  # noqa: F401
)
from world.kernel_grids import (
    largest_component,
    link,
    obstacle_grids,  # noqa: F401
)
from world.kernel_laws import (  # noqa: F401
    goal_robot,
    key,
    law_block,
    obstacle_robot,
    robot_robot,
    uniform1,
)
from world.kernel_parts import (
    _PREFILTER,
    at_goal,
    control,
    inside_after_move,
    move,
    near_walls,
    obstacle_candidates,
    occluded,
    pair_cache,
    push,
    reaches,
    robot_candidates,
    robot_columns,
    robot_grid,
    saw,
    sensed,
    settle,
)
from world.kernel_sight import _walls_between, sight_blocked
from world.kernel_walls import _near_walls, _near_width

BRUTE_FORCE_MAX = 64

# ----------------------------------------------------------------------------- step
SQRT2 = math.sqrt(2.0)
P_SENSOR_ROBOT, P_SENSOR_OBSTACLE, P_SENSOR_GOAL = 4, 14, 15


@nb.njit(cache=True, inline="always", error_model="numpy")
def _robot_forces(i, buf, cnt, p, dim, g, active_b, spin_b, law, square, desired, ranges,
                  brute, d2, cache, parent, occlusion, certify, geo, sight, noise,
                  vis_ids_i, kout):
    """Robot ``i`` and the ``cnt`` robots of ``buf`` (ascending): its robot-robot force
    ``(f0, f1, f2)``, how many it sees (the first ``kout`` into ``vis_ids_i``) and how
    many are within the connection range (both active; the pairs joined in ``parent``).

    Grouped (a call of more than 30 arguments cannot be inlined): ranges (sensor range,
    connection range, squared reach x prefilter); cache (the pair cache: on, state,
    distance, force; with one genome and no sensor noise a pair (j, i), j < i, reuses
    what (i, j)'s visit stored: 0 out of reach, 1 not visible, 2 visible without force,
    3 visible with the force, a - b == -(b - a) exactly); geo (the environment's
    obstacles, their grid, walls, near lists, wall reach, counts); sight (the
    line-of-sight certificates, world.kernel_sight); noise (noisy, seed, tick, sigma).
    """
    sensor_range, conn_range, pre2 = ranges
    cached, cstate, cdist, cforce = cache
    noisy, seed, tick, noise_sensor = noise
    f0 = 0.0
    f1 = 0.0
    f2 = 0.0
    nvis = 0
    ndist = 0
    for t in range(cnt):
        j = buf[t]
        e0 = p[j, 0] - p[i, 0]
        e1 = p[j, 1] - p[i, 1]
        e2 = p[j, 2] - p[i, 2] if dim == 3 else 0.0
        if cached and j < i:  # what (j, i)'s visit found
            st = cstate[j, i]
            if st != 0 and active_b[i] and active_b[j] and cdist[j, i] <= conn_range:
                ndist += 1
            if st >= 2:
                nvis = saw(vis_ids_i, nvis, kout, j)
            if st == 3:
                f0, f1, f2 = push(f0, f1, f2, cforce[j, i], e0, e1, e2)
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
        if active_b[i] and active_b[j] and r <= conn_range:
            ndist += 1
            if i < j:
                link(parent, i, j)
        if not (r <= sensor_range) or (occlusion and occluded(p, i, j, dim, certify, geo,
                                                               sight)):
            continue
        nvis = saw(vis_ids_i, nvis, kout, j)
        if cached:
            cstate[i, j] = 2
        e0, e1, e2, rn = sensed(e0, e1, e2, r, dim, noisy, seed, i, tick, P_SENSOR_ROBOT, j,
                                noise_sensor)
        if rn > 0.0:
            want = SQRT2 * desired if square and spin_b[j] == spin_b[i] else desired
            s = robot_robot(law, g, rn, want) * (1.0 / rn)
            if cached:
                cforce[i, j] = s
                cstate[i, j] = 3
            f0, f1, f2 = push(f0, f1, f2, s, e0, e1, e2)
    return f0, f1, f2, nvis, ndist


@nb.njit(cache=True, inline="always", error_model="numpy")
def _obstacle_forces(f0, f1, f2, i, p, dim, g, law, obs_b, rad_b, obuf, ocnt, margin,
                     safety, noisy, seed, tick, noise_sensor):
    """``f`` plus the obstacle-robot forces on robot ``i`` from the ``ocnt`` candidates
    of ``obuf`` (ascending index) it senses within ``margin`` of their surface."""
    for t in range(ocnt):
        m = obuf[t]
        e0 = obs_b[m, 0] - p[i, 0]
        e1 = obs_b[m, 1] - p[i, 1]
        e2 = 0.0
        r2 = e0 * e0 + e1 * e1
        if dim == 3:
            e2 = obs_b[m, 2] - p[i, 2]
            r2 = r2 + e2 * e2
        sense = rad_b[m] + margin
        if r2 > sense * sense * _PREFILTER:
            continue
        rn = math.sqrt(r2)
        if not (rn <= sense):
            continue
        e0, e1, e2, rn = sensed(e0, e1, e2, rn, dim, noisy, seed, i, tick, P_SENSOR_OBSTACLE,
                                m, noise_sensor)
        if rn > 0.0:
            inner = rad_b[m] + 10.0 if safety else 0.0
            s = obstacle_robot(law, g, rn, sense, inner) * (1.0 / rn)
            f0, f1, f2 = push(f0, f1, f2, s, e0, e1, e2)
    return f0, f1, f2


@nb.njit(cache=True, inline="always", error_model="numpy")
def _wall_forces(f0, f1, i, p, g, law, whalf_b, wnear_i, wpoint_i, wcnt, margin, safety,
                 noisy, seed, tick, noise_sensor, nobs):
    """``f`` plus the forces of the walls of robot ``i``'s near list: obstacle ``M + w``
    of radius ``half`` at the nearest axis point (2D)."""
    for t in range(wcnt):
        w = wnear_i[t]
        sense = whalf_b[w] + margin
        e0 = wpoint_i[t, 0] - p[i, 0]  # the nearest axis point, from the near list
        e1 = wpoint_i[t, 1] - p[i, 1]
        r2 = e0 * e0 + e1 * e1
        if r2 > sense * sense * _PREFILTER:
            continue
        rn = math.sqrt(r2)
        if not (rn <= sense):
            continue
        e0, e1, _, rn = sensed(e0, e1, 0.0, rn, 2, noisy, seed, i, tick, P_SENSOR_OBSTACLE,
                               nobs + w, noise_sensor)
        if rn > 0.0:
            inner = whalf_b[w] + 10.0 if safety else 0.0
            s = obstacle_robot(law, g, rn, sense, inner) * (1.0 / rn)
            f0 = f0 - s * e0
            f1 = f1 - s * e1
    return f0, f1


@nb.njit(cache=True, inline="always", error_model="numpy")
def _goal_force(f0, f1, f2, i, p, goal_i, dim, g, law, desired, goal_model, noisy, seed,
                tick, noise_sensor):
    """``f`` plus the goal-robot force on robot ``i`` toward its goal ``goal_i (D,)``."""
    e0 = goal_i[0] - p[i, 0]
    e1 = goal_i[1] - p[i, 1]
    e2 = goal_i[2] - p[i, 2] if dim == 3 else 0.0
    rn2 = e0 * e0 + e1 * e1
    if dim == 3:
        rn2 = rn2 + e2 * e2
    e0, e1, e2, rn = sensed(e0, e1, e2, math.sqrt(rn2), dim, noisy, seed, i, tick,
                            P_SENSOR_GOAL, 0, noise_sensor)
    if rn > 0.0:
        s = goal_robot(law, g, rn, desired, goal_model) * (1.0 / rn)
        f0, f1, f2 = push(f0, f1, f2, s, e0, e1, e2)
    return f0, f1, f2


# The pieces of the step that call a force law: a user law's step (world.kernel_factory)
# is compiled from their source with its own magnitude.
LAW_PIECES = (_robot_forces, _obstacle_forces, _wall_forces, _goal_force)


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
    """One step of B environments (the arguments: the module docstring, "The step").

    Per robot, in order: the robots it considers, their forces (and who it sees and is
    linked to), the obstacles', the walls', the goal's, the controller, the move, the
    contacts at the new position; per environment then the largest component.
    """
    nb_env, n, dim = pos.shape
    kout = out_vis_ids.shape[2]
    fri = 3 * law_block(law)  # the friction allele follows the three blocks
    reach_cell, pre2, wreach, travel = reaches(sensor_range, conn_range, margin, robot_radius,
                                               vmax, dt, occlusion)
    noisy = noise_sensor > 0.0
    nobs = obs.shape[1]
    nwall = wseg.shape[1]
    brute = n <= BRUTE_FORCE_MAX
    for b in nb.prange(nb_env):
        p = pos[b]
        seed = seeds[b]
        buf = np.empty(max(n, 1), np.int64)
        obuf = np.empty(max(oitems.shape[1], 1), np.int64)
        parent = np.arange(n)
        px, py, pz, d2 = robot_columns(p, n, dim, brute)
        x0, y0, cell, nx, ny, cstart, citems = robot_grid(p, n, brute, reach_cell)
        # the walls' lists: the short grid (``ncells``) or, with occlusion, the long one
        grid = ((wcells[b], witems[b], wmeta[b]) if occlusion
                else (ncells[b], nitems[b], nmeta[b]))
        wcnt_all, wnear, wpoint = near_walls(p, n, wseg[b], whalf[b], grid, wreach)
        certify = occlusion and sight_state.shape[1] == n
        obs_b = obs[b]  # views made once per environment, not once per pair
        rad_b = rad[b]
        cache = pair_cache(genomes[b], n, brute, noisy)
        geo = (obs_b, rad_b, ocells[b], oitems[b], ometa[b], wseg[b], whalf[b], wcnt_all,
               wnear, wreach, nobs, nwall)
        sight = (sight_state[b], sight_margin2[b], sight_at[b], sight_cap)
        noise = (noisy, seed, tick, noise_sensor)
        for i in range(n):
            g = genomes[b, i]
            cnt = robot_candidates(i, n, brute, px, py, pz, d2, dim, pre2, p, x0, y0, cell,
                                   nx, ny, cstart, citems, buf)
            f0, f1, f2, nvis, ndist = _robot_forces(
                i, buf, cnt, p, dim, g, active[b], spin[b], law, square, desired,
                (sensor_range, conn_range, pre2), brute, d2, cache, parent, occlusion,
                certify, geo, sight, noise, out_vis_ids[b, i], kout)
            out_vis_count[b, i] = nvis
            out_dist_nbrs[b, i] = ndist
            ocnt = obstacle_candidates(p[i, 0], p[i, 1], ometa[b], ocells[b], oitems[b], obuf)
            f0, f1, f2 = _obstacle_forces(f0, f1, f2, i, p, dim, g, law, obs_b, rad_b, obuf,
                                          ocnt, margin, safety, noisy, seed, tick,
                                          noise_sensor)
            wcnt = wcnt_all[i]
            f0, f1 = _wall_forces(f0, f1, i, p, g, law, whalf[b], wnear[i], wpoint[i], wcnt,
                                  margin, safety, noisy, seed, tick, noise_sensor, nobs)
            f0, f1, f2 = _goal_force(f0, f1, f2, i, p, goal[b, i], dim, g, law, desired,
                                     goal_model, noisy, seed, tick, noise_sensor)
            v0, v1, v2 = control(f0, f1, f2, vel[b, i, 0], vel[b, i, 1],
                                 vel[b, i, 2] if dim == 3 else 0.0, g[fri], dt, mass, vmax,
                                 dim, active[b, i])
            v0, v1, v2, q0, q1, q2 = move(v0, v1, v2, p[i, 0], p[i, 1],
                                          p[i, 2] if dim == 3 else 0.0, seed, i, tick,
                                          noise_act, vmax, dt, dim, walls, wall_low,
                                          wall_high)
            settle(i, q0, q1, q2, v0, v1, v2, dim, out_pos[b], out_vel[b])
            inside = inside_after_move(q0, q1, q2, p[i, 0], p[i, 1], dim, obs_b, rad_b, obuf,
                                       ocnt, wseg[b], whalf[b], wnear[i], wpoint[i], wcnt,
                                       robot_radius, travel)
            out_inside[b, i] = inside
            out_hit[b, i] = inside and not was_inside[b, i]
            out_at_goal[b, i] = at_goal(q0, q1, q2, goal[b, i], dim, reach)
        out_lcc[b] = largest_component(parent, active[b], n)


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
