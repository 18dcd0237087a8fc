"""Every piece of the compiled steps that calls a force law, and the laws themselves.

The pair laws (the scalar twins of ``agents.laws``: Newtonian and Lennard-Jones, each
the same expression in the same order as its numpy original) and the pieces of
``world.kernel.step`` and ``world.kernel.wide`` that call them: a robot's side of a pair,
a pair from its lower id, the obstacles', walls' and goal's forces, and the wide step's
per-robot gather and move. The steps reach them through this module (``laws.robot_pair``),
so for a user's law ``world.kernel.factory`` compiles this whole module again, with the
law's magnitude in place of :func:`pair_magnitude` and its block size in place of
:func:`law_block`, and the steps with it: no list of pieces is kept by hand. No
fastmath: contraction into FMA would change the last bit.
"""

from __future__ import annotations

import math

import numba as nb

from world.kernel.grids import link
from world.kernel.motion import at_goal, control, inside_after_move, move, settle
from world.kernel.neighbours import _PREFILTER, obstacle_hood
from world.kernel.sensing import occluded, push, saw, sensed

SQRT2 = math.sqrt(2.0)
P_SENSOR_ROBOT, P_SENSOR_OBSTACLE, P_SENSOR_GOAL = 4, 14, 15
LINKS_KEPT = 16


# ----------------------------------------------------------------------------- laws
@nb.njit(cache=True, error_model="numpy")
def pair_magnitude(law, g, base, r, desired):
    """Scalar twin of ``agents.laws.pair_magnitude``; g: genome row ``(G,)``."""
    if law == 1:
        eps = g[base]
        c = g[base + 1]
        d = g[base + 2]
        fmax = g[base + 3]
        inv = 1.0 / r
        q = desired * inv
        q2 = q * q
        q6 = q2 * q2 * q2
        q12 = q6 * q6
        f = 24.0 * eps * (2.0 * d * q12 - c * q6) * inv
    else:
        big_g = g[base]
        p = g[base + 1]
        fmax = g[base + 2]
        mag = big_g / math.pow(r, p)
        f = mag if r < desired else -mag
    return min(max(f, -fmax), fmax)


@nb.njit(cache=True, error_model="numpy")
def law_block(law):
    """Alleles per interaction block: 4 Lennard-Jones, 3 Newtonian (a user law's kernel,
    built by ``world.kernel.factory``, has its own)."""
    return 4 if law == 1 else 3


@nb.njit(cache=True, error_model="numpy")
def robot_robot(law, g, r, desired):
    f = pair_magnitude(law, g, 0, r, desired)
    if law == 0 and not (r <= 1.5 * desired):  # the Newtonian cut-off
        f = 0.0
    return f


@nb.njit(cache=True, error_model="numpy")
def obstacle_robot(law, g, r, sense, inner):
    block = law_block(law)
    f = pair_magnitude(law, g, block, r, sense)
    f = max(f, 0.0)
    if r < inner:
        f = g[2 * block - 1]
    return f


@nb.njit(cache=True, error_model="numpy")
def goal_robot(law, g, r, desired, model=0):
    """Twin of ``agents.laws.goal_robot``: 0 particle, 1 constant, 2 true distance."""
    block = law_block(law)
    if model == 1:
        return -g[3 * block - 1]
    if model == 2:
        return pair_magnitude(law, g, 2 * block, r, desired)
    r_eff = min(r, 1.5 * desired)
    return pair_magnitude(law, g, 2 * block, r_eff, desired)



# ----------------------------------------------------------------------------- pieces
@nb.njit(cache=True, inline="always", error_model="numpy")
def robot_side(i, j, e0, e1, e2, r, dim, genomes_b, spin_b, law, square, desired, noise, force):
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
def robot_pair(i, j, r2, p, genomes_b, active_b, spin_b, consts, parent, geo, sight, noise, force,
               nvis, ndist, vis_ids):
    """Robots ``i < j`` at squared distance ``r2`` (within the prefilter's reach), both
    sides at once: linked and counted within the connection range (both active), each
    seen by the other within the sensor range and line of sight, and each one's force
    from the other pushed into ``force``.

    Pairs come in ascending (i, j), so every robot meets its partners in ascending id
    (the lower ones while they are visited, then its own), the order the reference sums
    in. ``same`` (one genome, no sensor noise): ``j``'s magnitude is ``i``'s (the same
    distance, ``p[i] - p[j] == -(p[j] - p[i])`` exactly). Grouped (at most 16 arguments a
    piece; scalars only, since a tuple of arrays built in the loop measured slower):
    consts (dim, same, law, square, desired, sensor range, connection range, occlusion
    on, certificates used); geo, sight: as :func:`world.kernel.sensing.occluded`; noise
    (noisy, seed, tick, sigma). Written:
    force ``(N, 3)``, seen counts ``nvis (N,)``, linked counts ``ndist (N,)``, seen ids
    ``vis_ids (N, K)``, passed one by one: numba's parallel loop lost the writes of an
    inlined piece to arrays it took from a tuple built in the loop.
    """
    dim, same, law, square, desired, sensor_range, conn_range, occlusion, certify = consts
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
    s = robot_side(i, j, e0, e1, e2, r, dim, genomes_b, spin_b, law, square, desired, noise,
                   force)
    if same:
        if r > 0.0:  # no noise: the sensed distance is the true one
            force[j, 0], force[j, 1], force[j, 2] = push(force[j, 0], force[j, 1],
                                                         force[j, 2], s, -e0, -e1, -e2)
    else:
        robot_side(j, i, -e0, -e1, -e2, r, dim, genomes_b, spin_b, law, square, desired,
                   noise, force)


@nb.njit(cache=True, inline="always", error_model="numpy")
def obstacle_forces(f0, f1, f2, i, p, dim, g, law, obs_b, rad_b, hood, lo, hi, margin, safety,
                    noise):
    """``f`` plus the obstacle-robot forces on robot ``i`` from the candidates
    ``hood[lo:hi]`` (ascending index) it senses within ``margin`` of their surface;
    noise as :func:`robot_side`'s."""
    noisy, seed, tick, noise_sensor = noise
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
def wall_forces(f0, f1, i, p, g, law, whalf_b, wnear_i, wpoint_i, wcnt, margin, safety, noise,
                nobs):
    """``f`` plus the forces of the walls of robot ``i``'s near list: obstacle ``M + w``
    of radius ``half`` at the nearest axis point (2D)."""
    noisy, seed, tick, noise_sensor = noise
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
def goal_force(f0, f1, f2, i, p, goal_i, dim, g, law, desired, goal_model, noise):
    """``f`` plus the goal-robot force on robot ``i`` toward its goal ``goal_i (D,)``."""
    noisy, seed, tick, noise_sensor = noise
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


@nb.njit(cache=True, inline="always", error_model="numpy")
def gather_robot(i, buf, rbuf, p, genomes_b, active_b, spin_b, consts, geo, sight, force, nvis,
                 ndist, vis_ids, links, nlinks):
    """Robot ``i``'s side of every pair it is in, ascending partner id: its force
    ``force[i]``, whom it sees, how many robots it is linked to, and its links to later
    robots (``links (N, LINKS_KEPT)``, ``nlinks (N,)`` counting those not kept). Each
    row is written only here, and zeroed here first rather than filled array-wide before
    the loop: in a parallel function every such fill is a parallel region of its own.
    buf, rbuf: its ``cnt`` partners and their squared distances
    (``world.kernel.wide._block_robots``); consts (scalars: cnt, dim, law, square, desired,
    sensor range, connection range, occlusion on, then noise's four as
    :func:`robot_side` takes them; flat: a tuple in this one trips numba's array analysis
    in the parallel loop)."""
    (cnt, dim, law, square, desired, sensor_range, conn_range, occlusion, noisy, seed, tick,
     noise_sensor) = consts
    noise = (noisy, seed, tick, noise_sensor)
    force[i, 0] = force[i, 1] = force[i, 2] = 0.0
    nvis[i] = ndist[i] = nlinks[i] = 0
    for t in range(cnt):
        j = buf[t]
        r = math.sqrt(rbuf[t])
        if active_b[i] and active_b[j] and r <= conn_range:
            ndist[i] += 1
            if j > i:
                if nlinks[i] < LINKS_KEPT:
                    links[i, nlinks[i]] = j
                nlinks[i] += 1
        if not (r <= sensor_range) or (occlusion and occluded(p, i, j, dim, False, geo,
                                                               sight)):
            continue
        saw(vis_ids, nvis, i, j)
        e0 = p[j, 0] - p[i, 0]
        e1 = p[j, 1] - p[i, 1]
        e2 = p[j, 2] - p[i, 2] if dim == 3 else 0.0
        robot_side(i, j, e0, e1, e2, r, dim, genomes_b, spin_b, law, square, desired, noise,
                   force)


@nb.njit(cache=True, inline="always", error_model="numpy")
def move_robot(i, p, force, g, consts, wb, bodyc, goal_b, vel_b, active_b, was_inside_b,
               out_pos_b, out_vel_b, out_inside_b, out_hit_b, out_at_goal_b):
    """Robot ``i`` (genome row ``g``): the obstacles', walls' and goal's forces added to
    its robot forces ``force[i]``, the controller, the move and the contacts, as the fused
    step does them. Grouped, made once per environment: wb (obstacles, their grid and
    neighbourhoods, walls, the near lists, the obstacle count), bodyc (friction allele,
    dt, mass, vmax, actuation noise, robot radius, one step's travel, goal reach, walls
    on, wall low/high, margin, safety zone), consts (scalars: dim, law, desired, goal
    model, then noise's four as :func:`robot_side` takes them). The outputs come one by
    one: numba's parallel loop lost the writes of an inlined piece to arrays it took from
    a tuple."""
    dim, law, desired, goal_model, noisy, seed, tick, noise_sensor = consts
    noise = (noisy, seed, tick, noise_sensor)
    obs_b, rad_b, ometa_b, hcells_b, hood_b, wseg_b, whalf_b, wcnt_all, wnear, wpoint, nobs = wb
    (fri, dt, mass, vmax, noise_act, robot_radius, travel, reach, walls, wall_low, wall_high,
     margin, safety) = bodyc
    lo, hi = obstacle_hood(p[i, 0], p[i, 1], ometa_b, hcells_b)
    f0, f1, f2 = force[i, 0], force[i, 1], force[i, 2]
    wcnt = wcnt_all[i]
    if active_b[i]:  # a robot off the task stands still: control zeroes it anyway
        f0, f1, f2 = obstacle_forces(f0, f1, f2, i, p, dim, g, law, obs_b, rad_b, hood_b, lo,
                                     hi, margin, safety, noise)
        if wcnt > 0:
            f0, f1 = wall_forces(f0, f1, i, p, g, law, whalf_b, wnear[i], wpoint[i], wcnt,
                                 margin, safety, noise, nobs)
        f0, f1, f2 = goal_force(f0, f1, f2, i, p, goal_b[i], dim, g, law, desired, goal_model,
                                noise)
    v0, v1, v2 = control(f0, f1, f2, vel_b[i, 0], vel_b[i, 1],
                         vel_b[i, 2] if dim == 3 else 0.0, g[fri], dt, mass, vmax, dim,
                         active_b[i])
    v0, v1, v2, q0, q1, q2 = move(v0, v1, v2, p[i, 0], p[i, 1], p[i, 2] if dim == 3 else 0.0,
                                  seed, i, tick, noise_act, vmax, dt, dim, walls, wall_low,
                                  wall_high)
    settle(i, q0, q1, q2, v0, v1, v2, dim, out_pos_b, out_vel_b)
    inside = inside_after_move(q0, q1, q2, p[i, 0], p[i, 1], dim, obs_b, rad_b, hood_b,
                               wseg_b, whalf_b, wnear[i], wpoint[i], (lo, hi, wcnt),
                               (robot_radius, travel))
    out_inside_b[i] = inside
    out_hit_b[i] = inside and not was_inside_b[i]
    out_at_goal_b[i] = at_goal(q0, q1, q2, goal_b[i], dim, reach)
