"""Seeded world layouts: start cluster, goals and obstacles for a scenario and a seed.

The layout of an environment is a pure function of (scenario, env seed): the same seed
gives the same world alone or inside a batch.

Decisions (docs/worlds.md):
- Start: robots uniform in a disc (ball in 3D) of radius ``start_radius x R``; its
  centre is ``start_radius x R + 50`` from the bottom-left corner of the field, or from
  the left edge at mid-height of the corridor.
- Goal of stage k: uniform in ``x in [0.8 W, 0.95 W]``, ``y (z) in [0.1 H, 0.9 H]`` of the
  stage's own box (the corridor's stages lie end to end along x).
- Obstacles: uniform in the stage box, rejected when closer than ``keep_out + Ro`` to
  the edge of the start cluster (stage 0) or of the previous goal (later stages: the
  swarm restarts there) and to the edge of the stage's goal. Obstacles may overlap.
- Placed obstacles (``[obstacles] placed``, docs/culdesac.md) follow the random ones,
  with their own radii, in the stage whose x range holds their centre; they draw no
  random numbers and have no keep-out.
- Walls (``[walls] segments`` and ``map``, 2D): the same in every layout, drawn after
  the random numbers; the start cluster must clear every wall (else ScenarioError) and a
  goal drawn within a wall (its square reaching into the wall's thickness) is drawn
  again, up to 100 times (worlds without walls draw exactly as before).
- Spins (square lattices): robot id parity.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from agents import rng
from world.maps import walls_from_png
from world.medium import segment_distance
from world.scenario import Scenario, ScenarioError


@dataclass(frozen=True)
class Layout:
    """One environment.

    start: ``(N, D)`` initial robot positions; spin: ``(N,)`` int8;
    goals: ``(S, D)`` goal centres per stage; stage_low/stage_high: ``(S, D)`` box of
    each stage; obstacles: ``(M_total, D)`` centres; radii: ``(M_total,)``;
    obstacle_stage: ``(M_total,)`` stage index of each obstacle; walls: ``(W, 4)`` axis
    segments ``x1, y1, x2, y2``; wall_radius: ``(W,)`` half thicknesses (units).
    """

    start: np.ndarray
    spin: np.ndarray
    goals: np.ndarray
    stage_low: np.ndarray
    stage_high: np.ndarray
    obstacles: np.ndarray
    radii: np.ndarray
    obstacle_stage: np.ndarray
    walls: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    wall_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))


def drawn_walls(sc: Scenario) -> np.ndarray:
    """``(W, 5)`` the scenario's walls ``x1, y1, x2, y2, thickness``: segments, then map."""
    rows = np.array(sc.walls_segments, dtype=np.float64).reshape(-1, 5)
    if sc.walls_map:
        rows = np.concatenate([rows, walls_from_png(sc.walls_map, sc.walls_map_scale,
                                                    sc.walls_map_threshold,
                                                    source=f"{sc.source}: [walls] map")])
    return rows


def _wall_distance(walls: np.ndarray, point: np.ndarray) -> np.ndarray:
    """``(W,)`` distance from ``point (2,)`` to each wall's axis."""
    return segment_distance(walls[:, 0:2], walls[:, 2:4], point[None, :])


def start_centre(sc: Scenario) -> np.ndarray:
    r = sc.robots_start_radius * sc.R + 50.0
    c = np.full(sc.world_dimension, r)
    if sc.world_kind == "corridor":
        c[1:] = np.array(sc.extent[1:]) / 2.0
    return c


def _ball(gen: np.random.Generator, n: int, dim: int, radius: float) -> np.ndarray:
    direction = gen.normal(size=(n, dim))
    direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-12)
    return direction * (radius * gen.uniform(size=(n, 1)) ** (1.0 / dim))


def generate(sc: Scenario, seed: int) -> Layout:
    """The layout of the environment with seed ``seed``."""
    dim, stages = sc.world_dimension, sc.world_stages
    extent = np.array(sc.extent)
    gen = rng.generator(seed, rng.PURPOSE["scenario"])
    centre = start_centre(sc)
    start_r = sc.robots_start_radius * sc.R
    start = centre + _ball(gen, sc.robots_count, dim, start_r)
    spin = (np.arange(sc.robots_count) % 2).astype(np.int8)

    walls = drawn_walls(sc)
    half = walls[:, 4] / 2.0
    if len(walls):
        gap = _wall_distance(walls, centre) - half - start_r - sc.robots_radius
        if (gap < 0).any():
            w = int(np.argmin(gap))
            raise ScenarioError(f"{sc.source}: the start cluster (centre {centre.tolist()}, "
                                f"radius {start_r:g}) overlaps wall {w} "
                                f"{walls[w].tolist()}; move the wall or the start")
    low = np.zeros((stages, dim))
    low[:, 0] = np.arange(stages) * extent[0]
    high = low + extent
    goals = np.zeros((stages, dim))
    ro = sc.obstacles_radius
    goal_extent = sc.goal_size / 2.0 * np.sqrt(dim)
    for k in range(stages):
        for _attempt in range(100):
            frac = np.concatenate([[gen.uniform(0.8, 0.95)],
                                   gen.uniform(0.1, 0.9, size=dim - 1)])
            goals[k] = low[k] + frac * extent
            if not len(walls) or (_wall_distance(walls, goals[k]) >= half + goal_extent).all():
                break
        else:
            raise ScenarioError(f"{sc.source}: the goal of stage {k} falls inside a wall in "
                                f"100 draws (x in [0.8, 0.95], y in [0.1, 0.9] of the stage); "
                                f"clear that region of walls")

    obstacles, stage_of = [], []
    for k in range(stages):
        keep = [(goals[k], goal_extent)]
        keep.append((centre, start_r) if k == 0 else (goals[k - 1], goal_extent))
        got = np.zeros((0, dim))
        for _attempt in range(1000):
            need = sc.obstacles_count - len(got)
            if need <= 0:
                break
            cand = low[k] + gen.uniform(size=(max(4 * need, 16), dim)) * extent
            ok = np.ones(len(cand), bool)
            for point, reach in keep:
                dist = np.linalg.norm(cand - point, axis=1)
                ok &= dist >= reach + sc.obstacles_keep_out + ro
            got = np.concatenate([got, cand[ok][:need]])
        if len(got) < sc.obstacles_count:
            raise ScenarioError(
                f"{sc.source}: cannot place {sc.obstacles_count} obstacles in stage {k} with "
                f"keep_out {sc.obstacles_keep_out:g}; enlarge the world or lower the count"
            )
        obstacles.append(got)
        stage_of.append(np.full(len(got), k))
    obs = np.concatenate(obstacles) if obstacles else np.zeros((0, dim))
    radii = np.full(len(obs), ro)
    obstacle_stage = np.concatenate(stage_of).astype(np.int64)
    if sc.obstacles_placed:
        placed = np.array(sc.obstacles_placed, dtype=np.float64)
        obs = np.concatenate([obs, placed[:, :dim]])
        radii = np.concatenate([radii, placed[:, dim]])
        where = np.clip(np.floor(placed[:, 0] / extent[0]), 0, stages - 1).astype(np.int64)
        obstacle_stage = np.concatenate([obstacle_stage, where])
    return Layout(
        start=start,
        spin=spin,
        goals=goals,
        stage_low=low,
        stage_high=high,
        obstacles=obs,
        radii=radii,
        obstacle_stage=obstacle_stage,
        walls=walls[:, :4].copy(),
        wall_radius=half,
    )
