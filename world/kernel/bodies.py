"""The body half of the step, compiled, for a world whose minds run elsewhere.

A world process takes its robots' velocity commands from their agents and only moves
the bodies (``world.engine.BatchEngine.apply``): a command or the coast ``(1 -
friction) v``, actuation noise, the speed limit, ``p <- p + v dt``, the walls, then
the contacts on the new position. ``world.body`` does this in numpy, one array pass
per operation, with an ``(N, M)`` robot-obstacle distance matrix for the contacts (at
60 robots in the corridor about a tenth of the world's serial time per tick).
``body_step`` does it per robot with the fused step's own pieces (``world.kernel.motion``
and the same obstacle and wall lists), so its results equal the fused step's and the
numpy reference's bit for bit (tests/test_body_step.py).

Poses that come from outside (a hardware body's reports) can jump anywhere, past the
obstacle lists a step's travel allows: the engine keeps the numpy path for those.
"""

from __future__ import annotations

import numba as nb

from world.kernel.motion import at_goal, inside_after_move, move, settle
from world.kernel.neighbours import near_walls, obstacle_hood, reaches


@nb.njit(cache=True, error_model="numpy")
def body_step(pos, vel, goal, was_inside, seeds, tick, moves, obstacles, segments, body,
              out_pos, out_vel, out_inside, out_hit, out_at_goal):
    """Move B environments' N robots by their commands; write the outputs.

    pos, vel, goal ``(B, N, D)`` (units, units/step); was_inside ``(B, N)`` bool; seeds
    ``(B,)`` int64; tick: the step's number; moves: ``(commands (B, N, D) units/step,
    has_command (B, N) bool, friction)``; obstacles, segments, body: the groups of
    ``world.kernel.inputs``. Written: out_pos/out_vel ``(B, N, D)``, out_inside,
    out_hit, out_at_goal ``(B, N)`` bool."""
    commands, has_command, friction = moves
    obs, rad, ocells, oitems, ometa, hcells, hitems = obstacles
    wseg, whalf, wcells, witems, wmeta, ncells, nitems, nmeta = segments
    (sensor_range, conn_range, occlusion, margin, safety, vmax, dt, mass, robot_radius, reach,
     walls, wall_low, wall_high, noise_sensor, noise_act) = body
    nb_env, n, dim = pos.shape
    _cell, _pre2, wreach, travel = reaches(sensor_range, conn_range, margin, robot_radius,
                                           vmax, dt, occlusion)
    coast = 1.0 - friction
    for b in range(nb_env):
        p, v, seed = pos[b], vel[b], seeds[b]
        # the walls' lists of the fused step (the same grid, the same reach)
        grid = ((wcells[b], witems[b], wmeta[b]) if occlusion
                else (ncells[b], nitems[b], nmeta[b]))
        wcnt_all, wnear, wpoint = near_walls(p, n, wseg[b], whalf[b], grid, wreach)
        obs_b, rad_b, ometa_b, hcells_b, hood_b = obs[b], rad[b], ometa[b], hcells[b], hitems[b]
        wseg_b, whalf_b, goal_b, cmd_b, has_b = wseg[b], whalf[b], goal[b], commands[b], \
            has_command[b]
        out_pos_b, out_vel_b = out_pos[b], out_vel[b]
        for i in range(n):
            if has_b[i]:
                v0, v1 = cmd_b[i, 0], cmd_b[i, 1]
                v2 = cmd_b[i, 2] if dim == 3 else 0.0
            else:
                v0, v1 = coast * v[i, 0], coast * v[i, 1]
                v2 = coast * v[i, 2] if dim == 3 else 0.0
            v0, v1, v2, q0, q1, q2 = move(v0, v1, v2, p[i, 0], p[i, 1],
                                          p[i, 2] if dim == 3 else 0.0, seed, i, tick,
                                          noise_act, vmax, dt, dim, walls, wall_low,
                                          wall_high)
            settle(i, q0, q1, q2, v0, v1, v2, dim, out_pos_b, out_vel_b)
            lo, hi = obstacle_hood(p[i, 0], p[i, 1], ometa_b, hcells_b)
            inside = inside_after_move(q0, q1, q2, p[i, 0], p[i, 1], dim, obs_b, rad_b, hood_b,
                                       wseg_b, whalf_b, wnear[i], wpoint[i],
                                       (lo, hi, wcnt_all[i]), (robot_radius, travel))
            out_inside[b, i] = inside
            out_hit[b, i] = inside and not was_inside[b, i]
            out_at_goal[b, i] = at_goal(q0, q1, q2, goal_b[i], dim, reach)
