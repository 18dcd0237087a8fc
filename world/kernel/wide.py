"""The batch step for one large environment, spread over threads (numba ``prange``).

``world.kernel.step.fused_step`` runs its environments in parallel and each environment on
one thread: one environment of 10,000 robots keeps one core busy. :func:`wide_step`
takes the same arguments and writes the same outputs, bit for bit
(tests/test_kernel_wide.py), but splits the robots of each environment into chunks that
run in parallel. The fused step visits each pair once, from its lower id, and pushes
both sides; here each robot gathers its own side of every pair it is in, so no two
threads write one robot:

- its partners are every robot within reach, ascending id (the lower ones first,
  then the higher: the order in which the fused step's pairs reach it, so each force is
  summed in the same order);
- its side of a pair is the expression the fused step uses for that side (the true
  offset to the partner, negated exactly, and the same distance: ``(-x)^2 == x^2``);
- who it sees, and how many robots it is linked to, come in the same order;
- the links themselves (union-find, for the largest component) are joined after the
  parallel part, serially, in the fused step's order (ascending (i, j)).

The robots are taken in the order of the robot grid's cells (each robot's result
depends on nothing else, so the order is free), with their coordinates copied in that
order: the 3 x 3 cells around a robot are three contiguous runs of memory. The rows of
cells go to ``CHUNKS`` interleaved chunks, so every thread works all over the swarm.

Each pair's distance and force are computed twice (once per side), so on one thread
this is slower than the fused step; it pays when a second core is there (bench engine's
scale rows). Lines of sight are tested directly (pure), never through the certificates
of ``world.kernel.sight``: with occlusion on, the engine keeps the fused step.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from world.kernel import laws
from world.kernel.grids import _sort_by_id, largest_component, link
from world.kernel.laws import LINKS_KEPT
from world.kernel.neighbours import grid_robots, near_walls, reaches, robot_grid

# parallel chunks; chunk c takes the cell rows c, c + CHUNKS, c + 2 CHUNKS, ...: numba
# hands each thread an equal run of chunks, and interleaved rows spread every thread
# over the whole swarm (contiguous ones would give one thread the dearer part of it).
# A constant, not the thread count (reading that in the kernel keeps numba from caching
# it): at most this many threads share one environment.
CHUNKS = 8



@nb.njit(cache=True, inline="always", error_model="numpy")
def _block_robots(si, i, cx, cy, nx, ny, cstart, citems, sxyz, dim, pre2, buf, rbuf):
    """Robot ``i`` (slot ``si`` of the grid's items, in cell ``(cx, cy)``): every other
    robot within ``sqrt(pre2)``, ascending, into ``buf`` with the squared distances in
    ``rbuf``; how many. The coordinates ``sxyz (3, N)`` are in the grid's item order, so
    each row of the 3 x 3 block is one contiguous run (its three cells are consecutive)."""
    sx, sy, sz = sxyz[0], sxyz[1], sxyz[2]
    gx0, gx1 = max(cx - 1, 0), min(cx + 1, nx - 1)
    cnt = 0
    for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
        for s in range(cstart[gy * nx + gx0], cstart[gy * nx + gx1 + 1]):
            j = citems[s]
            e0 = sx[s] - sx[si]  # p[j] - p[i], as the fused step takes it
            e1 = sy[s] - sy[si]
            r2 = e0 * e0 + e1 * e1
            if dim == 3:
                e2 = sz[s] - sz[si]
                r2 = r2 + e2 * e2
            buf[cnt] = j
            rbuf[cnt] = r2
            cnt += (j != i) & (not (r2 > pre2))
    _sort_by_id(buf, rbuf, cnt)
    return cnt


@nb.njit(cache=True, error_model="numpy")
def _in_item_order(p, n, dim, citems):
    """``(3, N)``: the robots' coordinates in the grid's item order (z 0 in 2D)."""
    sxyz = np.zeros((3, n))
    for s in range(n):
        for d in range(dim):
            sxyz[d, s] = p[citems[s], d]
    return sxyz


@nb.njit(cache=True, error_model="numpy")
def _most_in_a_block(rgrid):
    """The most robots in the 3 x 3 cells around any cell of the robot grid (``rgrid``
    of ``world.kernel.neighbours.robot_grid``): room enough for any robot's scan, so a
    chunk's scratch need not hold ``N``."""
    _, _, _, nx, ny, cstart, _ = rgrid
    most = 1
    for cy in range(ny):
        for cx in range(nx):
            total = 0
            for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
                total += (cstart[gy * nx + min(cx + 1, nx - 1) + 1]
                          - cstart[gy * nx + max(cx - 1, 0)])
            most = max(most, total)
    return most


@nb.njit(cache=True, error_model="numpy")
def _join_links(n, links, nlinks, active_b, conn_range, dim, pre2, p, rgrid):
    """The union-find of the links, joined in ascending (i, j) as the fused step joins
    them; a robot with more than ``LINKS_KEPT`` later links has them found again."""
    parent = np.arange(n)
    buf, rbuf = np.empty(max(n, 1), np.int64), np.empty(max(n, 1))  # for those robots
    for i in range(n):
        if nlinks[i] <= LINKS_KEPT:
            for t in range(nlinks[i]):
                link(parent, i, links[i, t])
            continue
        cnt = grid_robots(i, dim, pre2, p, rgrid, buf, rbuf)
        for t in range(cnt):
            j = buf[t]
            if active_b[i] and active_b[j] and math.sqrt(rbuf[t]) <= conn_range:
                link(parent, i, j)
    return parent


@nb.njit(cache=True, parallel=True, error_model="numpy")
def wide_step(
    swarm, obstacles, segments, forces, body, out_pos, out_vel, out_inside, out_hit,
    out_at_goal, out_dist_nbrs, out_lcc, out_vis_count, out_vis_ids, certificates,
):
    """One step, the inputs and outputs of ``world.kernel.step.fused_step``; the
    environments one after another, the robots of each in parallel chunks."""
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
    for b in range(nb_env):
        p, seed = pos[b], seeds[b]
        force = np.empty((n, 3))  # each robot's row zeroed where it is gathered
        rgrid = robot_grid(p, n, False, reach_cell)
        grid = ((wcells[b], witems[b], wmeta[b]) if occlusion
                else (ncells[b], nitems[b], nmeta[b]))
        wcnt_all, wnear, wpoint = near_walls(p, n, wseg[b], whalf[b], grid, wreach)
        obs_b, rad_b, ometa_b, hcells_b, hood_b = obs[b], rad[b], ometa[b], hcells[b], hitems[b]
        wseg_b, whalf_b, active_b, genomes_b, goal_b = (wseg[b], whalf[b], active[b],
                                                        genomes[b], goal[b])
        vel_b, out_pos_b, out_vel_b, spin_b = vel[b], out_pos[b], out_vel[b], spin[b]
        geo = (obs_b, rad_b, ocells[b], oitems[b], ometa_b, wseg_b, whalf_b, wcnt_all, wnear,
               wreach, nobs, nwall)
        sight = (sight_state[b], sight_margin2[b], sight_at[b], sight_cap)
        nvis, ndist, vis_ids = out_vis_count[b], out_dist_nbrs[b], out_vis_ids[b]
        links, nlinks = np.empty((n, LINKS_KEPT), np.int64), np.empty(n, np.int64)
        wb = (obs_b, rad_b, ometa_b, hcells_b, hood_b, wseg_b, whalf_b, wcnt_all, wnear,
              wpoint, nobs)
        bodyc = (fri, dt, mass, vmax, noise_act, robot_radius, travel, reach, walls,
                 wall_low, wall_high, margin, safety)
        lawm = (dim, law, desired, goal_model, noisy, seed, tick, noise_sensor)
        was_inside_b = was_inside[b]
        out_inside_b, out_hit_b, out_at_goal_b = out_inside[b], out_hit[b], out_at_goal[b]
        block = _most_in_a_block(rgrid)
        _, _, _, nx, ny, cstart, citems = rgrid
        sxyz = _in_item_order(p, n, dim, citems)
        nchunk = min(ny, CHUNKS)
        for c in nb.prange(nchunk):
            buf, rbuf = np.empty(block, np.int64), np.empty(block)
            for cc in range((ny - c + nchunk - 1) // nchunk * nx):
                cy, cx = c + (cc // nx) * nchunk, cc % nx
                for si in range(cstart[cy * nx + cx], cstart[cy * nx + cx + 1]):
                    i = citems[si]
                    cnt = _block_robots(si, i, cx, cy, nx, ny, cstart, citems, sxyz, dim, pre2,
                                        buf, rbuf)
                    laws.gather_robot(i, buf, rbuf, p, genomes_b, active_b, spin_b,
                                      (cnt, dim, law, square, desired, sensor_range, conn_range,
                                       occlusion, noisy, seed, tick, noise_sensor), geo, sight,
                                      force, nvis, ndist, vis_ids, links, nlinks)
                    laws.move_robot(i, p, force, genomes_b[i], lawm, wb, bodyc, goal_b, vel_b,
                                    active_b, was_inside_b, out_pos_b, out_vel_b, out_inside_b,
                                    out_hit_b, out_at_goal_b)
        parent = _join_links(n, links, nlinks, active_b, conn_range, dim, pre2, p, rgrid)
        out_lcc[b] = largest_component(parent, active_b, n)

