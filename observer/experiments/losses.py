"""Where robots are lost: every robot a corridor stage leaves behind, classified at the close.

A robot is *lost* at a stage's close when it was active before the close and does not go
on (it never reached the stage's goal). Each lost robot gets the first class that fits,
tested in this order (the rule was written before any run was classified; every
threshold is one the robots themselves use):

1. ``near goal``: its distance to the goal centre is at most the goal radius plus one
   sensing range (it could sense robots inside the goal: ``reach + 1.5 R``).
2. ``still moving``: its displacement toward the goal over the last ``WINDOW`` ticks is
   at least ``stuck_speed x WINDOW`` (the learner's own speed threshold, 0.25 units per
   tick): it was making progress when time ran out.
3. ``stuck at obstacle``: an obstacle's edge is within the obstacle sensing margin plus
   one lattice spacing R (it stands where obstacle forces reach it, or almost).
4. ``cut off``: no other robot (active or left behind) within sensing range 1.5 R.
5. ``other``: not progressing, no obstacle near, with neighbours (a jam in the open).

Beside the classes, every lost robot is also counted as *alone* or not (no other robot
within sensing range, whatever its class): a trap shared with neighbours is a
cul-de-sac the group is stuck in, a lone one is a robot the swarm left.

The classes are measured from the world's state (a global observer's view, for the
report only: nothing here reaches a robot).
"""

from __future__ import annotations

import numpy as np

from observer.stepping import Reporter

CLASSES = ("near goal", "still moving", "stuck at obstacle", "cut off", "other")
WINDOW = 100  # ticks of displacement that decide "still moving"
STUCK_SPEED = 0.25  # units per tick: LearnerConfig.stuck_speed's default
KEEP_POSITIONS = 25  # runs whose lost robots' positions are kept for the picture


class LossTracker(Reporter):
    """Follows one batch of corridor runs (``world.online.OnlineEngine`` or a
    ``BatchEngine``) tick by tick: a reporter of ``observer.stepping.run_to_end``
    (:meth:`before` before each step, :meth:`after` with the step's result).

    ``counts``: ``(B, stages, classes)`` lost robots per run, stage and class;
    ``alone``: ``(B, stages)`` of those, the ones with no robot within sensing range;
    ``points``: ``[(run, stage, x in the stage, y, class index)]`` for the first
    ``KEEP_POSITIONS`` runs."""

    def __init__(self, engine, stages: int):
        self.eng = engine
        b, n, d = engine.pos.shape
        self.ring = np.zeros((WINDOW, b, n, d))
        self.counts = np.zeros((b, stages, len(CLASSES)), np.int64)
        self.alone = np.zeros((b, stages), np.int64)
        self.points: list[tuple[int, int, float, float, int]] = []
        self._active = engine.active.copy()

    def before(self, live=None) -> None:
        self._active = self.eng.active.copy()
        self.ring[self.eng.tick % WINDOW] = self.eng.pos

    def after(self, res, live=None) -> None:
        for env, stage, _surv, _dmg in res.closed:
            lost = np.nonzero(self._active[env] & ~self.eng.active[env])[0]
            if lost.size:
                self._classify(int(env), int(stage), lost)

    def _classify(self, e: int, stage: int, lost: np.ndarray) -> None:
        eng, sc = self.eng, self.eng.sc
        pos = eng.pos[e]
        goal = eng.goals[e, min(stage, eng.goals.shape[1] - 1)]
        back = self.ring[(eng.tick - WINDOW) % WINDOW, e] if eng.tick >= WINDOW else (
            self.ring[0, e])
        for i in lost:
            p = pos[i]
            to_goal = goal - p
            dist = float(np.sqrt(to_goal @ to_goal))
            alone = not _robot_near(pos, i, sc.sensor_range)
            self.alone[e, stage] += alone
            if dist <= sc.goal_radius + sc.sensor_range:
                k = 0
            else:
                ahead = (p - back[i]) @ to_goal / max(dist, 1e-12)
                if ahead >= STUCK_SPEED * WINDOW:
                    k = 1
                elif _obstacle_near(p, eng.obstacles[e], eng.radii[e],
                                    sc.obstacle_margin + sc.R):
                    k = 2
                elif alone:
                    k = 3
                else:
                    k = 4
            self.counts[e, stage, k] += 1
            if e < KEEP_POSITIONS:
                x = float(p[0] - stage * sc.world_width)
                self.points.append((e, stage, round(x, 1), round(float(p[1]), 1), k))


def _obstacle_near(p: np.ndarray, centres: np.ndarray, radii: np.ndarray, reach: float) -> bool:
    if centres.shape[0] == 0:
        return False
    gap = np.sqrt(((centres - p) ** 2).sum(axis=1)) - radii
    return bool((gap <= reach).any())


def _robot_near(pos: np.ndarray, i: int, reach: float) -> bool:
    d2 = ((pos - pos[i]) ** 2).sum(axis=1)
    d2[i] = np.inf
    return bool((d2 <= reach * reach).any())


def summary(counts: np.ndarray, alone: np.ndarray | None = None) -> dict:
    """Mean lost robots per run by class (over all stages) and by stage and class, from
    ``counts (runs, stages, classes)``; with ``alone (runs, stages)``, the mean per run
    of the lost with no robot in sensing range."""
    runs = max(1, counts.shape[0])
    out = {"classes": list(CLASSES),
           "per_run": (counts.sum(axis=(0, 1)) / runs).tolist(),
           "per_stage": (counts.sum(axis=0) / runs).tolist(),
           "total_per_run": float(counts.sum() / runs)}
    if alone is not None:
        out["alone_per_run"] = float(alone.sum() / runs)
    return out
