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
(``world.kernel.grids.obstacle_hoods``): one slice per robot, already sorted. Lines of
sight are reused across steps while their certificate holds (``world.kernel.sight``).

No fastmath: contraction into FMA would change the last bit. The step's pieces are in
``world.kernel.neighbours``, ``sensing`` and ``motion``; those that call a force law in
``world.kernel.laws``.

The step's inputs and outputs are the groups of ``world.kernel.inputs`` (one place
defines them for both steps).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from world.kernel import laws
from world.kernel.grids import largest_component
from world.kernel.motion import at_goal, control, inside_after_move, move, settle
from world.kernel.neighbours import (
    later_robots,
    near_walls,
    obstacle_hood,
    reaches,
    robot_columns,
    robot_grid,
)

BRUTE_FORCE_MAX = 64



@nb.njit(cache=True, parallel=True, error_model="numpy")
def fused_step(
    swarm, obstacles, segments, forces, body, out_pos, out_vel, out_inside, out_hit,
    out_at_goal, out_dist_nbrs, out_lcc, out_vis_count, out_vis_ids, certificates,
):
    """One step of B environments (inputs: ``world.kernel.inputs``): per robot its pairs,
    obstacles', walls' and goal's forces, controller, move, contacts."""
    pos, vel, active, goal, genomes, same_rules, spin, was_inside, seeds, tick = swarm
    obs, rad, ocells, oitems, ometa, hcells, hitems = obstacles
    wseg, whalf, wcells, witems, wmeta, ncells, nitems, nmeta = segments
    law, square, desired, goal_model = forces
    (sensor_range, conn_range, occlusion, margin, safety, vmax, dt, mass, robot_radius, reach,
     walls, wall_low, wall_high, noise_sensor, noise_act) = body
    sight_state, sight_margin2, sight_at, sight_cap = certificates
    nb_env, n, dim = pos.shape
    fri = 3 * laws.law_block(law)  # the friction allele follows the three blocks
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
        consts = (dim, not noisy and same_rules[b], law, square, desired, sensor_range,
                  conn_range, occlusion, certify)
        for i in range(n):  # every pair within reach once, ascending (i, j)
            cnt = later_robots(i, n, brute, cols, dim, pre2, p, rgrid, buf, rbuf)
            for t in range(cnt):
                laws.robot_pair(i, buf[t], rbuf[t], p, genomes_b, active_b, spin_b, consts,
                                parent, geo, sight, noise, force, nvis, ndist, vis_ids)
        for i in range(n):
            g = genomes_b[i]
            lo, hi = obstacle_hood(p[i, 0], p[i, 1], ometa_b, hcells_b)
            f0, f1, f2, wcnt = force[i, 0], force[i, 1], force[i, 2], wcnt_all[i]
            if active_b[i]:  # a robot off the task stands still: control zeroes it anyway
                f0, f1, f2 = laws.obstacle_forces(f0, f1, f2, i, p, dim, g, law, obs_b, rad_b,
                                                  hood_b, lo, hi, margin, safety, noise)
                if wcnt > 0:
                    f0, f1 = laws.wall_forces(f0, f1, i, p, g, law, whalf_b, wnear[i],
                                              wpoint[i], wcnt, margin, safety, noise, nobs)
                f0, f1, f2 = laws.goal_force(f0, f1, f2, i, p, goal_b[i], dim, g, law, desired,
                                             goal_model, noise)
            v0, v1, v2 = control(f0, f1, f2, vel_b[i, 0], vel_b[i, 1],
                                 vel_b[i, 2] if dim == 3 else 0.0, g[fri], dt, mass, vmax,
                                 dim, active_b[i])
            v0, v1, v2, q0, q1, q2 = move(v0, v1, v2, p[i, 0], p[i, 1],
                                          p[i, 2] if dim == 3 else 0.0, seed, i, tick,
                                          noise_act, vmax, dt, dim, walls, wall_low,
                                          wall_high)
            settle(i, q0, q1, q2, v0, v1, v2, dim, out_pos_b, out_vel_b)
            inside = inside_after_move(q0, q1, q2, p[i, 0], p[i, 1], dim, obs_b, rad_b, hood_b,
                                       wseg_b, whalf_b, wnear[i], wpoint[i], (lo, hi, wcnt),
                                       (robot_radius, travel))
            out_inside[b, i] = inside
            out_hit[b, i] = inside and not was_inside[b, i]
            out_at_goal[b, i] = at_goal(q0, q1, q2, goal_b[i], dim, reach)
        out_lcc[b] = largest_component(parent, active_b, n)

