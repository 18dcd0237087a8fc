"""The controller for one robot with Python floats: the agent process's fast path.

``control_one`` is ``agents.mind.control`` for N = 1 written with Python floats, the same
IEEE operations in the same order (``math.sqrt`` and ``math.pow`` are the C library's,
as in the kernel), so it is bit-identical to the vectorized controller and to the batch
kernel while skipping numpy's per-call cost on tiny arrays (about 4x faster here).
The distributed equivalence test (tests/integration) holds every pose of 20 agent
processes equal to the batch kernel's.
"""

from __future__ import annotations

import math

import numpy as np

from agents.genome import LENNARD_JONES, NEWTONIAN
from agents.law_registry import spec_for
from agents.laws import pair_magnitude
from agents.plane import pair_builtin, plane_command

SQRT2 = math.sqrt(2.0)


def _pair(law: int, g: list, base: int, r: float, desired: float) -> float:
    if law != LENNARD_JONES and law != NEWTONIAN:  # a registered law (agents.law_registry)
        return float(pair_magnitude(law, np.array(g), base, np.float64(r), np.float64(desired)))
    return pair_builtin(law, g, base, r, desired)


def _norm(v) -> float:
    r2 = v[0] * v[0]
    for k in range(1, len(v)):
        r2 = r2 + v[k] * v[k]
    return math.sqrt(r2)


def control_one(cfg, rules: np.ndarray, spin: np.ndarray, p) -> np.ndarray:
    """Velocity command ``(1, D)`` of one robot; the same contract as ``mind.control``."""
    v = control_lists(cfg, rules[0].tolist(), int(spin[0]), p.velocity[0].tolist(),
                      p.goal[0].tolist(), p.robot_rel[0].ravel().tolist(),
                      p.robot_id[0].tolist(), p.robot_spin[0].tolist(),
                      p.obstacle_rel[0].ravel().tolist(), p.obstacle_radius[0].tolist(),
                      bool(p.active[0]))
    return np.array([v])


def control_lists(cfg, g: list, spin: int, vel: list, goal: list, robot_rel: list,
                  robot_id: list, robot_spin: list, obstacle_rel: list,
                  obstacle_radius: list, active: bool) -> list:
    """The command (``D`` floats) from plain Python values: ``g`` the rules, ``robot_rel``
    and ``obstacle_rel`` flat (``K * D``, ``L * D``), ids -1 and radii 0 for empty slots.

    An agent process calls this straight from the validated message
    (``agents.protocol.tick.PerceptionView``): no numpy on the tick path. Plane robots
    under a built-in law take :func:`_control_plane`, the same operations written for
    two coordinates."""
    law = cfg.law
    if len(vel) == 2 and (law == LENNARD_JONES or law == NEWTONIAN):
        return _control_plane(cfg, g, spin, vel, goal, robot_rel, robot_id, robot_spin,
                              obstacle_rel, obstacle_radius, active)
    return control_any(cfg, g, spin, vel, goal, robot_rel, robot_id, robot_spin,
                       obstacle_rel, obstacle_radius, active)


def control_any(cfg, g: list, spin: int, vel: list, goal: list, robot_rel: list,
                robot_id: list, robot_spin: list, obstacle_rel: list,
                obstacle_radius: list, active: bool) -> list:
    """:func:`control_lists` for any dimension and any registered law."""
    law = cfg.law
    newtonian = law == NEWTONIAN
    block = 4 if law == LENNARD_JONES else 3 if newtonian else spec_for(law).block
    dim = len(vel)
    force = [0.0] * dim
    # robots, ascending id (empty slots add +0.0, exactly as the vectorized sum does)
    square = cfg.formation == 1
    for j, rid in enumerate(robot_id):
        rel = robot_rel[j * dim:(j + 1) * dim]
        r = _norm(rel)
        ok = rid >= 0 and r > 0.0
        rs = r if ok else 1.0
        desired = cfg.desired
        if square and robot_spin[j] == spin:  # SQUARE: like spins at sqrt 2 R
            desired = SQRT2 * cfg.desired
        f = 0.0
        if ok:
            f = _pair(law, g, 0, rs, desired)
            if newtonian and not (rs <= 1.5 * desired):
                f = 0.0
        s = f * (1.0 / rs)
        for c in range(dim):
            force[c] = force[c] - s * rel[c]
    # obstacles, ascending index
    for j, radius in enumerate(obstacle_radius):
        rel = obstacle_rel[j * dim:(j + 1) * dim]
        r = _norm(rel)
        ok = radius > 0.0 and r > 0.0
        rs = r if ok else 1.0
        f = 0.0
        if ok:
            f = max(_pair(law, g, block, rs, radius + cfg.obstacle_margin), 0.0)
            inner = radius + 10.0 if cfg.safety_zone else 0.0
            if rs < inner:
                f = g[2 * block - 1]
        s = f * (1.0 / rs)
        for c in range(dim):
            force[c] = force[c] - s * rel[c]
    # the goal: particle (seen at most 1.5 R away), constant pull fmax_g, or true distance
    r = _norm(goal)
    ok = r > 0.0
    rs = r if ok else 1.0
    f = 0.0
    if ok:
        model = cfg.goal_model
        if model == 1:
            f = -g[3 * block - 1]
        elif model == 2:
            f = _pair(law, g, 2 * block, rs, cfg.desired)
        else:
            f = _pair(law, g, 2 * block, min(rs, 1.5 * cfg.desired), cfg.desired)
    s = f * (1.0 / rs)
    force = [force[c] - s * goal[c] for c in range(dim)]
    # Fig 3.4: friction, dv = dt F / m, clamp to Vmax
    fr = g[3 * block]
    v = [(1.0 - fr) * vel[c] for c in range(dim)]
    v = [v[c] + cfg.dt * force[c] / cfg.mass for c in range(dim)]
    speed = _norm(v)
    if speed > cfg.vmax:
        v = [v[c] * cfg.vmax / speed for c in range(dim)]
    if not active:
        v = [0.0] * dim
    return v



def _control_plane(cfg, g: list, spin: int, vel: list, goal: list, robot_rel: list,
                   robot_id: list, robot_spin: list, obstacle_rel: list,
                   obstacle_radius: list, active: bool) -> list:
    """:func:`control_lists` for D = 2 and a built-in law: ``agents.plane.plane_command``,
    the source the compiled tick is built from (``agents.tick_compiled``), every
    operation in the same order as :func:`control_any` (so bit-identical)."""
    vx, vy = plane_command(plane_ints(cfg), plane_reals(cfg), g, spin,
                           (vel[0], vel[1], goal[0], goal[1]), robot_rel, 0, robot_id,
                           robot_spin, len(robot_id), obstacle_rel, 0, obstacle_radius, 0,
                           len(obstacle_radius), active)
    return [vx, vy]


def plane_ints(cfg) -> tuple:
    """The integer settings of ``agents.plane.plane_command`` from a MindConfig."""
    return (cfg.law, int(cfg.formation == 1), int(bool(cfg.safety_zone)), cfg.goal_model)


def plane_reals(cfg) -> tuple:
    """The real settings of ``agents.plane.plane_command`` from a MindConfig."""
    return (float(cfg.desired), float(cfg.obstacle_margin), float(cfg.dt), float(cfg.mass),
            float(cfg.vmax))
