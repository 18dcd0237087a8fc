"""Simulated bodies: integrate velocity commands, detect collisions and goal arrival.

The reference for the body half of ``world.kernel.step.fused_step`` (bit-identical):
actuation noise, the speed limit Vmax, ``p <- p + v dt``, walls, then contacts on the
new position. A robot without a command coasts: ``v <- (1 - friction) v``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agents import rng
from agents.mind import norm
from world.kernel.motion import P_ACTUATION
from world.kernel.sensing import SQRT3
from world.medium import segment_distance


@dataclass(frozen=True)
class BodyConfig:
    """vmax: units/step; dt; friction: coasting damping; walls with ``wall_low/high``
    ``(D,)`` bounds (axes >= 1 only); noise: actuation std as a fraction of vmax;
    robot_radius, reach (goal radius), all in units."""

    vmax: float
    dt: float
    friction: float
    walls: bool
    wall_low: np.ndarray
    wall_high: np.ndarray
    noise: float
    robot_radius: float
    reach: float


def move(cfg: BodyConfig, pos, vel, command, has_command, seed, ids, tick):
    """New ``(pos, vel)``; all arrays ``(N, D)`` except has_command/ids ``(N,)``.

    ``seed`` is the environment seed (scalar); ids the robots' ids for noise keys.
    """
    v = np.where(has_command[:, None], command, (1.0 - cfg.friction) * vel)
    if cfg.noise > 0.0:
        u = rng.uniform(seed, ids, tick, P_ACTUATION, v.shape[1])
        v = v + cfg.noise * cfg.vmax * SQRT3 * (2.0 * u - 1.0)
    speed = norm(v)
    fast = speed > cfg.vmax
    v = np.where(fast[:, None], v * cfg.vmax / np.where(fast, speed, 1.0)[:, None], v)
    new = pos + v * cfg.dt
    if cfg.walls:
        for k in range(1, pos.shape[1]):
            low = new[:, k] < cfg.wall_low[k]
            high = new[:, k] > cfg.wall_high[k]
            new[:, k] = np.where(low, cfg.wall_low[k], np.where(high, cfg.wall_high[k], new[:, k]))
            v[:, k] = np.where(low | high, 0.0, v[:, k])
    return new, v


def contacts(cfg: BodyConfig, pos, obstacles, radii, goal, walls=None, wall_half=None):
    """``(inside, at_goal)`` for positions ``(N, D)``.

    inside: the robot centre is closer than ``Ro + robot_radius`` to an obstacle centre
    (obstacles ``(M, D)``, radii ``(M,)``) or than ``half + robot_radius`` to a wall's
    axis (walls ``(W, 4)``, wall_half ``(W,)``); at_goal: within ``reach`` of ``goal (N, D)``.
    """
    if len(radii):
        d = norm(obstacles[None, :, :] - pos[:, None, :])
        inside = np.any(d < radii[None, :] + cfg.robot_radius, axis=1)
    else:
        inside = np.zeros(len(pos), bool)
    if walls is not None and len(walls):
        d = segment_distance(walls[None, :, 0:2], walls[None, :, 2:4], pos[:, None, :])
        inside = inside | np.any(d < wall_half[None, :] + cfg.robot_radius, axis=1)
    at_goal = norm(goal - pos) <= cfg.reach
    return inside, at_goal
