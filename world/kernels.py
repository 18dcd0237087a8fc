"""Compiled hot loop of the batch engine (numba): medium + controller + body in one pass.

``fused_step`` does, for B environments x N robots, exactly what the reference path
does with ``world.medium`` (who perceives whom), ``agents.mind.control`` (the force
law) and ``world.body`` (integration, collisions, goal): same sets, same summation
order (robots by ascending id, obstacles by ascending index, then the goal), same
expressions, so the results are bit-identical (tests/test_kernel_equivalence.py).

Cost grows with neighbours, not N^2: robots are binned into a uniform grid (cell >=
the largest interaction range) each step; each robot scans the 3 x 3 cells around it
(x, y; z is checked by distance). Swarms of at most ``BRUTE_FORCE_MAX`` robots skip the
robot grid and take the squared distances in one contiguous pass, which LLVM
vectorizes. Every pair within reach is visited once, from its lower id, for both sides
(distance, link, line of sight, and each side's force); with one genome for the whole
swarm and no sensor noise (offline evolution) the force magnitude is computed once. The
pairs come in ascending (i, j), so each robot still meets its partners in ascending id.
Obstacles come from static per-cell lists of the 3 x 3 cells around each cell
(``world.kernel_grids.obstacle_hoods``): one slice per robot, already sorted. Lines of
sight are reused across steps while their certificate holds (``world.kernel_sight``).

No fastmath: contraction into FMA would change the last bit. The step's pieces are in
``world.kernel_parts`` (and, those that call a force law, here).

The step (:func:`fused_step`). Inputs: pos, vel ``(B, N, D)``; active ``(B, N)`` bool;
goal ``(B, N, D)`` each robot's current goal; genomes ``(B, N, 13)`` (padded); spin
``(B, N)`` int8; same_rules ``(B,)`` bool, the environment's genome rows all equal
(``world.kernel_grids.same_rules``); was_inside ``(B, N)`` bool (inside an obstacle
after the previous move); seeds ``(B,)`` int64; obs ``(B, M, D)``, rad ``(B, M)``;
ocells/oitems/ometa: static obstacle grids (:func:`obstacle_grids`) whose cell is >=
max(radius + margin, radius + robot_radius + vmax dt), and hcells/hitems their 3 x 3
neighbourhoods (``obstacle_hoods``); wseg ``(B, W, 4)`` drawn walls (2D: ax, ay, bx, by)
with half thicknesses whalf ``(B, W)``, sensed and hit as obstacles ``M + w``
(``world.medium``), found through two static cell lists of :func:`wall_grids`:
``wcells/witems/wmeta`` built for lines of sight (expand >= the sensor range),
``ncells/nitems/nmeta`` for sensing and collisions (expand >= max(margin, robot_radius +
vmax dt)); wall_low/high ``(D,)`` (y, z kept inside when walls).
Outputs (written): out_pos/out_vel ``(B, N, D)``; out_inside/out_hit/out_at_goal ``(B,
N)``; out_dist_nbrs ``(B, N)`` robots within conn_range (active pairs); out_lcc ``(B,)``
largest connected component of active robots; out_vis_count ``(B, N)`` and out_vis_ids
``(B, N, K)`` visible robots (ids ascending, first K). sight_*: the line-of-sight
certificates of ``world.kernel_sight`` (``sight_cache``; used when occlusion is on and
``sight_state`` is ``(B, N, N)``), updated.
goal_model: 0 particle (default), 1 constant pull, 2 true distance (``agents.laws``).
"""

from __future__ import annotations

import math
import sys

import numba as nb
import numpy as np

from world import (
    kernel_geometry,
    kernel_grids,
    kernel_laws,
    kernel_parts,
    kernel_sight,
    kernel_walls,
)
from world.kernel_cache import drop_stale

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
    later_robots,
    move,
    near_walls,
    obstacle_hood,
    occluded,
    push,
    reaches,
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
def _side(i, j, e0, e1, e2, r, dim, genomes_b, spin_b, law, square, desired, noise, force):
    """Robot ``i``'s side of the visible pair (i, j) at the true offset ``e`` (to ``j``)
    and distance ``r``: its robot-robot force pushed into ``force[i]``; the magnitude per
    unit length (0.0 when the sensed distance is 0)."""
    noisy, seed, tick, noise_sensor = noise
    e0, e1, e2, rn = sensed(e0, e1, e2, r, dim, noisy, seed, i, tick, P_SENSOR_ROBOT, j,
                            noise_sensor)
    if not rn > 0.0:
        return 0.0
    want = SQRT2 * desired if square and spin_b[j] == spin_b[i] else desired
    s = robot_robot(law, genomes_b[i], rn, want) * (1.0 / rn)
    force[i, 0], force[i, 1], force[i, 2] = push(force[i, 0], force[i, 1], force[i, 2], s,
                                                 e0, e1, e2)
    return s


@nb.njit(cache=True, inline="always", error_model="numpy")
def _robot_pair(i, j, r2, p, dim, genomes_b, same, active_b, spin_b, law, square, desired,
                ranges, parent, occlusion, certify, geo, sight, noise, force, nvis, ndist,
                vis_ids):
    """Robots ``i < j`` at squared distance ``r2`` (within the prefilter's reach), both
    sides at once: linked and counted within the connection range (both active), each
    seen by the other within the sensor range and line of sight, and each one's force
    from the other pushed into ``force``.

    Pairs come in ascending (i, j), so every robot meets its partners in ascending id
    (the lower ones while they are visited, then its own), the order the reference sums
    in. ``same`` (one genome, no sensor noise): ``j``'s magnitude is ``i``'s (the same
    distance, ``p[i] - p[j] == -(p[j] - p[i])`` exactly). Grouped (a call of more than 30
    arguments cannot be inlined): ranges (sensor range, connection range); geo, sight:
    as :func:`world.kernel_parts.occluded`; noise (noisy, seed, tick, sigma). Written:
    force ``(N, 3)``, seen counts ``nvis (N,)``, linked counts ``ndist (N,)``, seen ids
    ``vis_ids (N, K)``, passed one by one: numba's parallel loop lost the writes of an
    inlined piece to arrays it took from a tuple built in the loop.
    """
    sensor_range, conn_range = ranges
    r = math.sqrt(r2)
    if active_b[i] and active_b[j] and r <= conn_range:
        ndist[i] += 1
        ndist[j] += 1
        link(parent, i, j)
    if not (r <= sensor_range) or (occlusion and occluded(p, i, j, dim, certify, geo,
                                                           sight)):
        return
    saw(vis_ids, nvis, i, j)
    saw(vis_ids, nvis, j, i)
    e0 = p[j, 0] - p[i, 0]
    e1 = p[j, 1] - p[i, 1]
    e2 = p[j, 2] - p[i, 2] if dim == 3 else 0.0
    s = _side(i, j, e0, e1, e2, r, dim, genomes_b, spin_b, law, square, desired, noise,
              force)
    if same:
        if r > 0.0:  # no noise: the sensed distance is the true one
            force[j, 0], force[j, 1], force[j, 2] = push(force[j, 0], force[j, 1],
                                                         force[j, 2], s, -e0, -e1, -e2)
    else:
        _side(j, i, -e0, -e1, -e2, r, dim, genomes_b, spin_b, law, square, desired, noise,
              force)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _obstacle_forces(f0, f1, f2, i, p, dim, g, law, obs_b, rad_b, hood, lo, hi, margin,
                     safety, noisy, seed, tick, noise_sensor):
    """``f`` plus the obstacle-robot forces on robot ``i`` from the candidates
    ``hood[lo:hi]`` (ascending index) it senses within ``margin`` of their surface."""
    for t in range(lo, hi):
        m = hood[t]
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
LAW_PIECES = (_side, _robot_pair, _obstacle_forces, _wall_forces, _goal_force)


@nb.njit(cache=True, parallel=True, error_model="numpy")
def fused_step(
    pos, vel, active, goal, genomes, same_rules, spin, was_inside, seeds, tick,
    obs, rad, ocells, oitems, ometa, hcells, hitems, wseg, whalf, wcells, witems, wmeta,
    ncells, nitems, nmeta, law, square, desired, sensor_range, conn_range, occlusion,
    margin, safety, vmax, dt, mass, robot_radius, reach, walls, wall_low, wall_high,
    noise_sensor, noise_act, out_pos, out_vel, out_inside, out_hit, out_at_goal, out_dist_nbrs,
    out_lcc, out_vis_count, out_vis_ids, sight_state, sight_margin2, sight_at, sight_cap,
    goal_model=0,
):
    """One step of B environments (arguments: the module docstring, "The step"): per robot
    its pairs, obstacles', walls' and goal's forces, controller, move, contacts."""
    nb_env, n, dim = pos.shape
    fri = 3 * law_block(law)  # the friction allele follows the three blocks
    reach_cell, pre2, wreach, travel = reaches(sensor_range, conn_range, margin, robot_radius,
                                               vmax, dt, occlusion)
    noisy, nobs, nwall = noise_sensor > 0.0, obs.shape[1], wseg.shape[1]
    brute = n <= BRUTE_FORCE_MAX
    for b in nb.prange(nb_env):
        p, seed = pos[b], seeds[b]
        buf, rbuf = np.empty(max(n, 1), np.int64), np.empty(max(n, 1))  # a robot's pairs
        parent, force = np.arange(n), np.zeros((n, 3))
        cols, rgrid = robot_columns(p, n, dim, brute), robot_grid(p, n, brute, reach_cell)
        # the walls' lists: the short grid (``ncells``) or, with occlusion, the long one
        grid = ((wcells[b], witems[b], wmeta[b]) if occlusion
                else (ncells[b], nitems[b], nmeta[b]))
        wcnt_all, wnear, wpoint = near_walls(p, n, wseg[b], whalf[b], grid, wreach)
        certify = occlusion and sight_state.shape[1] == n
        # views made once per environment, not once per robot
        obs_b, rad_b, ocells_b, oitems_b, ometa_b = (obs[b], rad[b], ocells[b], oitems[b],
                                                     ometa[b])
        wseg_b, whalf_b, active_b, genomes_b, goal_b = (wseg[b], whalf[b], active[b],
                                                        genomes[b], goal[b])
        vel_b, out_pos_b, out_vel_b, hcells_b, hood_b = (vel[b], out_pos[b], out_vel[b],
                                                         hcells[b], hitems[b])
        nvis, ndist = out_vis_count[b], out_dist_nbrs[b]
        nvis[:] = 0
        ndist[:] = 0
        geo = (obs_b, rad_b, ocells_b, oitems_b, ometa_b, wseg_b, whalf_b, wcnt_all, wnear,
               wreach, nobs, nwall)
        sight = (sight_state[b], sight_margin2[b], sight_at[b], sight_cap)
        noise = (noisy, seed, tick, noise_sensor)
        vis_ids = out_vis_ids[b]
        spin_b = spin[b]
        same = not noisy and same_rules[b]
        for i in range(n):  # every pair within reach once, ascending (i, j)
            cnt = later_robots(i, n, brute, cols, dim, pre2, p, rgrid, buf, rbuf)
            for t in range(cnt):
                _robot_pair(i, buf[t], rbuf[t], p, dim, genomes_b, same, active_b, spin_b,
                            law, square, desired, (sensor_range, conn_range), parent,
                            occlusion, certify, geo, sight, noise, force, nvis, ndist,
                            vis_ids)
        for i in range(n):
            g = genomes_b[i]
            lo, hi = obstacle_hood(p[i, 0], p[i, 1], ometa_b, hcells_b)
            f0, f1, f2, wcnt = force[i, 0], force[i, 1], force[i, 2], wcnt_all[i]
            if active_b[i]:  # a robot off the task stands still: control zeroes it anyway
                f0, f1, f2 = _obstacle_forces(f0, f1, f2, i, p, dim, g, law, obs_b, rad_b,
                                              hood_b, lo, hi, margin, safety, noisy, seed,
                                              tick, noise_sensor)
                if wcnt > 0:
                    f0, f1 = _wall_forces(f0, f1, i, p, g, law, whalf_b, wnear[i], wpoint[i],
                                          wcnt, margin, safety, noisy, seed, tick,
                                          noise_sensor, nobs)
                f0, f1, f2 = _goal_force(f0, f1, f2, i, p, goal_b[i], dim, g, law, desired,
                                         goal_model, noisy, seed, tick, noise_sensor)
            v0, v1, v2 = control(f0, f1, f2, vel_b[i, 0], vel_b[i, 1],
                                 vel_b[i, 2] if dim == 3 else 0.0, g[fri], dt, mass, vmax,
                                 dim, active_b[i])
            v0, v1, v2, q0, q1, q2 = move(v0, v1, v2, p[i, 0], p[i, 1],
                                          p[i, 2] if dim == 3 else 0.0, seed, i, tick,
                                          noise_act, vmax, dt, dim, walls, wall_low,
                                          wall_high)
            settle(i, q0, q1, q2, v0, v1, v2, dim, out_pos_b, out_vel_b)
            inside = inside_after_move(q0, q1, q2, p[i, 0], p[i, 1], dim, obs_b, rad_b, hood_b,
                                       lo, hi, wseg_b, whalf_b, wnear[i], wpoint[i], wcnt,
                                       robot_radius, travel)
            out_inside[b, i] = inside
            out_hit[b, i] = inside and not was_inside[b, i]
            out_at_goal[b, i] = at_goal(q0, q1, q2, goal_b[i], dim, reach)
        out_lcc[b] = largest_component(parent, active_b, n)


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


# numba's cache sees a change of this file only: drop every kernel's cached code when any
# kernel source changed (world.kernel_cache)
drop_stale([kernel_geometry, kernel_grids, kernel_laws, kernel_parts, kernel_sight,
            kernel_walls, sys.modules[__name__]], fused_step)
