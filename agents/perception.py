"""What a robot perceives at one tick: the mind's only view of the world.

Arrays have a leading axis of robots (N = 1 in an agent process, B*N in the batch
engine). Neighbour lists are padded: ``robot_id == -1`` and ``obstacle_radius == 0``
mark empty slots; valid entries come first, robots sorted by id and obstacles by
index, so every implementation sums forces in the same order.

Units: world units (the thesis' "units"; R = 50) and ticks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Perception:
    """Perception of N robots.

    velocity: ``(N, D)`` own velocity (odometry), units/tick.
    goal: ``(N, D)`` vector from the robot to its current goal centre.
    robot_rel: ``(N, K, D)`` vectors to visible robots (after range and occlusion).
    robot_id: ``(N, K)`` int64 ids of those robots, -1 in empty slots.
    robot_spin: ``(N, K)`` int8 spins of those robots (square lattices; else 0).
    obstacle_rel: ``(N, L, D)`` vectors to sensed obstacle centres.
    obstacle_radius: ``(N, L)`` their radii, 0 in empty slots.
    hit: ``(N,)`` bool, the robot entered an obstacle on its last move (a collision).
    damaged: ``(N,)`` bool, collided at least once in the current stage.
    at_goal: ``(N,)`` bool, within the goal radius (4 R).
    stage: ``(N,)`` int64 index of the robot's current goal (0 offline).
    active: ``(N,)`` bool, the robot still takes part (False: left behind, stopped).
    """

    velocity: np.ndarray
    goal: np.ndarray
    robot_rel: np.ndarray
    robot_id: np.ndarray
    robot_spin: np.ndarray
    obstacle_rel: np.ndarray
    obstacle_radius: np.ndarray
    hit: np.ndarray
    damaged: np.ndarray
    at_goal: np.ndarray
    stage: np.ndarray
    active: np.ndarray

    @property
    def n(self) -> int:
        return self.velocity.shape[0]

    @property
    def dim(self) -> int:
        return self.velocity.shape[1]


    def row(self, i: int) -> Perception:
        """The perception of robot ``i`` alone, trimmed to its own neighbours."""
        k = int((self.robot_id[i] >= 0).sum())
        m = int((self.obstacle_radius[i] > 0).sum())
        return Perception(
            velocity=self.velocity[i : i + 1].copy(),
            goal=self.goal[i : i + 1].copy(),
            robot_rel=self.robot_rel[i : i + 1, :k].copy(),
            robot_id=self.robot_id[i : i + 1, :k].copy(),
            robot_spin=self.robot_spin[i : i + 1, :k].copy(),
            obstacle_rel=self.obstacle_rel[i : i + 1, :m].copy(),
            obstacle_radius=self.obstacle_radius[i : i + 1, :m].copy(),
            hit=self.hit[i : i + 1].copy(),
            damaged=self.damaged[i : i + 1].copy(),
            at_goal=self.at_goal[i : i + 1].copy(),
            stage=self.stage[i : i + 1].copy(),
            active=self.active[i : i + 1].copy(),
        )


def empty(n: int, dim: int) -> Perception:
    """A perception of n robots that see nothing and stand still at the goal."""
    return Perception(
        velocity=np.zeros((n, dim)),
        goal=np.zeros((n, dim)),
        robot_rel=np.zeros((n, 0, dim)),
        robot_id=np.full((n, 0), -1, np.int64),
        robot_spin=np.zeros((n, 0), np.int8),
        obstacle_rel=np.zeros((n, 0, dim)),
        obstacle_radius=np.zeros((n, 0)),
        hit=np.zeros(n, bool),
        damaged=np.zeros(n, bool),
        at_goal=np.zeros(n, bool),
        stage=np.zeros(n, np.int64),
        active=np.ones(n, bool),
    )
