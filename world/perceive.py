"""Turn ground truth into each robot's perception, through the medium (reference path).

Used by the batch engine's reference path and by the world process, so the agents of
a distributed run perceive exactly what the kernel's robots perceive.
"""

from __future__ import annotations

import numpy as np

from agents import rng
from agents.perception import Perception
from world import medium
from world.kernel.laws import P_SENSOR_GOAL, P_SENSOR_OBSTACLE, P_SENSOR_ROBOT
from world.kernel.sensing import SQRT3


def _noise(sigma, seed, observer, tick, purpose, observed):
    if sigma <= 0.0:
        return 1.0
    u = rng.uniform(seed, observer, tick, purpose, 1, observed)[..., 0]
    return 1.0 + sigma * SQRT3 * (2.0 * u - 1.0)


def _robots_seen(pos, spin, visible, noise, seed, tick, compiled=False):
    """The robots each robot sees (``visible``: ``(N, N)`` bool, or the lists ``(ids,
    counts)`` of ``medium.lists_of``): ids ``(N, K)`` (-1 padding), the noisy relative
    positions ``(N, K, D)`` and the spins ``(N, K)`` int8 (0.0 and 0 in empty slots).
    ``compiled`` without noise: ``world.kernel.visible.robots_seen_plain``, the same."""
    n = len(pos)
    ids = visible[0] if isinstance(visible, tuple) else medium.lists_of(visible)[0]
    if compiled and noise <= 0.0:
        from world.kernel.visible import robots_seen_plain  # lazy: the world's path

        rel, spins = robots_seen_plain(pos, ids, spin)
        return ids, rel, spins
    valid = ids >= 0
    safe = np.where(valid, ids, 0)
    observer = np.arange(n)[:, None]
    rel = pos[safe] - pos[:, None, :]
    rel = rel * np.asarray(_noise(noise, seed, observer, tick, P_SENSOR_ROBOT, safe))[..., None]
    spins = np.where(valid, spin[safe], 0).astype(np.int8)
    return ids, np.where(valid[..., None], rel, 0.0), spins


def _obstacles_seen(pos, centres, radii, margin, noise, seed, tick, compiled=False):
    """The obstacles (and wall points) each robot senses within ``margin`` of their
    surface: noisy relative centres ``(N, K, D)`` and radii ``(N, K)``, 0 as padding.
    centres ``(N, M', D)``, radii ``(M',)``."""
    n = len(pos)
    if len(radii) and compiled:
        from world.kernel.visible import sensed_mask  # lazy: the world's path, compiled

        seen = sensed_mask(pos, centres, radii, margin)
    elif len(radii):
        seen = medium.sensed(pos, centres, radii, margin)
    else:
        seen = np.zeros((n, 0), bool)
    oids, _ = medium.lists_of(seen)
    ovalid = oids >= 0
    osafe = np.where(ovalid, oids, 0)
    picked = (np.take_along_axis(centres, osafe[..., None], axis=1) if len(radii)
              else np.zeros(osafe.shape + (pos.shape[1],)))
    orel = picked - pos[:, None, :]
    orel = orel * np.asarray(_noise(noise, seed, np.arange(n)[:, None], tick,
                                    P_SENSOR_OBSTACLE, osafe))[..., None]
    orel = np.where(ovalid[..., None], orel, 0.0)
    orad = np.where(ovalid, radii[osafe] if len(radii) else 0.0, 0.0)
    return orel, orad


def perceive(
    pos: np.ndarray,
    vel: np.ndarray,
    goal: np.ndarray,
    spin: np.ndarray,
    obstacles: np.ndarray,
    radii: np.ndarray,
    *,
    sensor_range: float,
    obstacle_margin: float,
    occlusion: bool,
    noise: float,
    seed: int,
    tick: int,
    hit: np.ndarray,
    damaged: np.ndarray,
    at_goal: np.ndarray,
    stage: np.ndarray,
    active: np.ndarray,
    visible: np.ndarray | None = None,
    walls: np.ndarray | None = None,
    wall_half: np.ndarray | None = None,
    compiled: bool = False,
) -> Perception:
    """Perception of the N robots of one environment.

    pos, vel, goal: ``(N, D)``; spin ``(N,)``; obstacles ``(M, D)``, radii ``(M,)``;
    flags ``(N,)``; walls ``(W, 4)`` with half thicknesses ``(W,)`` (2D). ``visible``
    (``(N, N)`` bool, or its lists ``(ids (N, K), counts (N,))``) may be passed when
    already computed. Robot ids are the indices 0..N-1.
    A wall is perceived as obstacle ``M + w`` of radius ``half`` centred at its axis point
    nearest to the robot (``world.medium``), after the M obstacles. ``compiled``: the
    obstacles sensed by ``world.kernel.visible.sensed_mask`` (the same answers, compiled;
    the world's path), else in numpy (the reference).
    """
    n = len(pos)
    has_walls = walls is not None and len(walls) > 0
    if visible is None:
        visible = medium.robot_visibility(
            pos[None], sensor_range, obstacles[None], radii[None], occlusion,
            walls[None] if has_walls else None, wall_half[None] if has_walls else None,
        )[0]
    if has_walls:  # per-robot obstacle lists: the M obstacles, then the W virtual ones
        centres = np.concatenate([np.broadcast_to(obstacles, (n,) + obstacles.shape),
                                  medium.wall_points(pos, walls)], axis=1)  # (N, M+W, D)
        radii = np.concatenate([radii, wall_half])
    else:
        centres = np.broadcast_to(obstacles, (n,) + obstacles.shape)
    ids, rel, spins = _robots_seen(pos, spin, visible, noise, seed, tick, compiled)
    orel, orad = _obstacles_seen(pos, centres, radii, obstacle_margin, noise, seed, tick,
                                 compiled)
    g = goal - pos
    g = g * np.asarray(_noise(noise, seed, np.arange(n), tick, P_SENSOR_GOAL, 0))[..., None]
    return Perception(
        velocity=vel.copy(),
        goal=g,
        robot_rel=rel,
        robot_id=ids,
        robot_spin=spins,
        obstacle_rel=orel,
        obstacle_radius=orad,
        hit=hit.copy(),
        damaged=damaged.copy(),
        at_goal=at_goal.copy(),
        stage=stage.copy(),
        active=active.copy(),
    )
