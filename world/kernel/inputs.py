"""The steps' inputs, defined once: the groups ``fused_step`` and ``wide_step`` take.

Each group is a named tuple here, for the code that builds it (``world.engine``) and
for its readers; the engine hands the steps plain tuples (numba checks a plain tuple's
types in compiled code on every call, a named one in Python: tens of microseconds a
step) and each step unpacks every group in its first lines, in the order of the fields
below (tests/test_kernel_inputs.py holds both steps to it). Adding an input is one
field here, its value in the engine, and its name in the steps' unpacking.

The arrays a step writes in its parallel loop are parameters of their own, never taken
from a tuple: numba's ``prange`` drops the writes to an array unpacked from a tuple
argument (the outputs came back untouched; tests/test_kernel_inputs.py keeps a
two-line reproduction). So :data:`Outputs` names them and the steps take them one by
one, in its order.

Shapes: B environments, N robots, D dimensions (2 or 3), M obstacles, W walls, K the
visible ids kept per robot.
"""

from __future__ import annotations

from collections import namedtuple

# pos, vel, goal (B, N, D): positions, velocities (units/step), each robot's current
# goal; active, was_inside (B, N) bool (on the task; inside an obstacle after the last
# move); genomes (B, N, 13) padded rules; same_rules (B,) bool (every genome row of
# the environment equal); spin (B, N) int8; seeds (B,) int64; tick: the step's number
Swarm = namedtuple("Swarm", "pos vel active goal genomes same_rules spin was_inside seeds "
                            "tick")

# obs (B, M, D), rad (B, M); ocells, oitems, ometa: the static obstacle grids
# (world.kernel.grids.obstacle_grids: cell >= max(radius + margin, radius + robot_radius
# + vmax dt)); hcells, hitems: their 3 x 3 neighbourhoods (obstacle_hoods)
Obstacles = namedtuple("Obstacles", "obs rad ocells oitems ometa hcells hitems")

# wseg (B, W, 4) drawn walls (2D: ax, ay, bx, by), whalf (B, W) half thicknesses, sensed
# and hit as obstacles M + w; wcells/witems/wmeta: their cell lists for lines of sight
# (expand >= the sensor range), ncells/nitems/nmeta: for sensing and collisions (expand
# >= max(margin, robot_radius + vmax dt)) (world.kernel.geometry.wall_grids)
Segments = namedtuple("Segments", "wseg whalf wcells witems wmeta ncells nitems nmeta")

# law: 0 Newtonian, 1 Lennard-Jones (or a user law's id); square: the square formation;
# desired: R; goal_model: 0 particle, 1 constant pull, 2 true distance (agents.laws)
Forces = namedtuple("Forces", "law square desired goal_model")

# ranges (sensor, connection; conn_range is 1.5 R); occlusion on; the obstacle margin
# and safety zone; the body's vmax (units/step), dt, mass, radius; reach: the goal
# radius; walls: y (and z) kept inside [wall_low, wall_high] (D,); the noise levels
Body = namedtuple("Body", "sensor_range conn_range occlusion margin safety vmax dt mass "
                          "robot_radius reach walls wall_low wall_high noise_sensor "
                          "noise_act")

# written: out_pos/out_vel (B, N, D); out_inside/out_hit/out_at_goal (B, N) bool;
# out_dist_nbrs (B, N) robots within conn_range (active pairs); out_lcc (B,) the
# largest connected component of active robots; out_vis_count (B, N) and out_vis_ids
# (B, N, K) the visible robots (ids ascending, the first K)
Outputs = namedtuple("Outputs", "out_pos out_vel out_inside out_hit out_at_goal "
                                "out_dist_nbrs out_lcc out_vis_count out_vis_ids")

# the line-of-sight certificates of world.kernel.sight (sight_cache; used when occlusion
# is on and sight_state is (B, N, N)), updated in place; sight_cap: their length cap
Certificates = namedtuple("Certificates", "sight_state sight_margin2 sight_at sight_cap")

# the groups the steps take as tuples, in order (each parameter a group's name in lower
# case), then the outputs one by one, then the certificates: fused_step(swarm,
# obstacles, segments, forces, body, out_pos, ..., out_vis_ids, certificates), and
# wide_step the same
STEP_INPUTS = (Swarm, Obstacles, Segments, Forces, Body, Certificates)
STEP_PARAMETERS = (*(g.__name__.lower() for g in STEP_INPUTS[:-1]), *Outputs._fields,
                   "certificates")


def plain(*groups) -> tuple:
    """The groups as the steps take them: plain tuples."""
    return tuple(tuple(g) for g in groups)
