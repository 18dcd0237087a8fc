"""The law-free pieces of the fused step (``world.kernel.step.fused_step``), one robot at a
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

from world.kernel.geometry import point_segment_distance
from world.kernel.neighbours import _PREFILTER, _UNDER
from world.kernel.rng import key, uniform1
from world.kernel.sensing import SQRT3

P_ACTUATION = 5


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
def inside_after_move(q0, q1, q2, x0, x1, dim, obs_b, rad_b, hood, wseg_b, whalf_b, wnear_i,
                      wpoint_i, span, radii):
    """Whether the robot at its new position ``q`` is inside an obstacle (of the
    candidates ``hood[lo:hi]`` of its old position ``x``: the grid cell is >= max radius +
    robot radius + vmax dt) or a wall of its near list (its first ``wcnt``). span: (lo,
    hi, wcnt); radii: (the robot's radius, one step's travel)."""
    lo, hi, wcnt = span
    robot_radius, travel = radii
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
