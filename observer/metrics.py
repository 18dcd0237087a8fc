"""The performance module (thesis §5.3): metrics of one run and of many.

- collisions: robots that collided with an obstacle at least once;
- connectivity: the minimum over the run of the largest connected component
  (robots connected within 1.5 R);
- reachability: % of robots within 4 R of the goal at the end; ``reachability_ever``
  the % that were there at any step (the other reading of §5.3's "reach the goal");
- time to goal: the first step at which >= 80% of the robots are at the goal
  (None if never: the thesis' '-' entries);
- series: connectivity and % at goal per step (Figs 5.4, 5.5);
- online runs: survivors and damaged survivors at each goal (Figs 6.3-7.5).

The accumulator consumes ``world.engine.StepResult`` objects (batch engine) or the
same fields read back from a run record, so live and offline metrics share one code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

TIME_TO_GOAL_FRACTION = 0.8


@dataclass
class RunMetrics:
    """Metrics of one environment run."""

    collisions: int
    connectivity: int
    reachability: float
    time_to_goal: int | None
    ticks: int
    connectivity_series: np.ndarray = field(repr=False)
    at_goal_series: np.ndarray = field(repr=False)  # % at goal per step
    survivors: list[int] = field(default_factory=list)
    damaged_survivors: list[int] = field(default_factory=list)
    reachability_ever: float = 0.0

    def summary(self) -> dict:
        return {
            "collisions": self.collisions,
            "connectivity": self.connectivity,
            "reachability": self.reachability,
            "reachability_ever": self.reachability_ever,
            "time_to_goal": self.time_to_goal,
            "ticks": self.ticks,
            "survivors": list(self.survivors),
            "damaged_survivors": list(self.damaged_survivors),
        }


class Accumulator:
    """Accumulates per-step results of B environments of N robots."""

    def __init__(self, n_envs: int, n_robots: int):
        self.B, self.N = n_envs, n_robots
        self.collided = np.zeros((n_envs, n_robots), bool)
        self.min_lcc = np.full(n_envs, n_robots, np.int64)
        self.t80 = np.full(n_envs, -1, np.int64)
        self.ticks = np.zeros(n_envs, np.int64)
        self.final_at_goal = np.zeros(n_envs, np.int64)
        self.ever_at_goal = np.zeros((n_envs, n_robots), bool)
        self.conn: list[np.ndarray] = []
        self.goal_pct: list[np.ndarray] = []
        self.survivors: list[list[int]] = [[] for _ in range(n_envs)]
        self.damaged: list[list[int]] = [[] for _ in range(n_envs)]

    def update(self, tick: int, lcc, at_goal, inside, live, closed=()) -> None:
        """Fold in one step.

        tick: steps done; lcc ``(B,)``; at_goal/inside ``(B, N)``; live ``(B,)`` envs that
        stepped; closed: ``(env, stage, survivors, damaged)`` tuples.
        """
        live = np.asarray(live, bool)
        self.collided |= inside & live[:, None]
        self.min_lcc = np.where(live, np.minimum(self.min_lcc, lcc), self.min_lcc)
        count = at_goal.sum(axis=1)
        reached = (live & (self.t80 < 0)
                   & (count >= math.ceil(TIME_TO_GOAL_FRACTION * self.N - 1e-9)))
        self.t80[reached] = tick
        self.ticks[live] = tick
        self.final_at_goal = np.where(live, count, self.final_at_goal)
        self.ever_at_goal |= at_goal & live[:, None]
        self.conn.append(np.where(live, lcc, self.conn[-1] if self.conn else lcc))
        pct = 100.0 * count / self.N
        self.goal_pct.append(np.where(live, pct, self.goal_pct[-1] if self.goal_pct else pct))
        for env, _stage, surv, dmg in closed:
            self.survivors[env].append(surv)
            self.damaged[env].append(dmg)

    def results(self) -> list[RunMetrics]:
        conn = np.array(self.conn).reshape(-1, self.B)
        pct = np.array(self.goal_pct).reshape(-1, self.B)
        return [
            RunMetrics(
                collisions=int(self.collided[e].sum()),
                connectivity=int(self.min_lcc[e]),
                reachability=float(100.0 * self.final_at_goal[e] / self.N),
                reachability_ever=float(100.0 * self.ever_at_goal[e].sum() / self.N),
                time_to_goal=None if self.t80[e] < 0 else int(self.t80[e]),
                ticks=int(self.ticks[e]),
                connectivity_series=conn[:, e],
                at_goal_series=pct[:, e],
                survivors=self.survivors[e],
                damaged_survivors=self.damaged[e],
            )
            for e in range(self.B)
        ]


def aggregate(runs: list[RunMetrics]) -> dict:
    """Means and spreads over runs. ``time_to_goal`` is the mean over the runs that got
    80% to the goal, or None when at most half of them did (the thesis' '-')."""
    def stats(values):
        a = np.asarray(values, dtype=np.float64)
        return {"mean": float(a.mean()), "std": float(a.std()), "min": float(a.min()),
                "max": float(a.max())}

    ttg = [r.time_to_goal for r in runs if r.time_to_goal is not None]
    out = {
        "runs": len(runs),
        "collisions": stats([r.collisions for r in runs]),
        "connectivity": stats([r.connectivity for r in runs]),
        "reachability": stats([r.reachability for r in runs]),
        "reachability_ever": stats([r.reachability_ever for r in runs]),
        "time_to_goal": stats(ttg) if len(ttg) * 2 > len(runs) else None,
        "time_to_goal_runs": len(ttg),
    }
    return out


def from_record(rec) -> RunMetrics:
    """Metrics of a recorded run (``world.record.Record``), with the same accumulator
    as the batch engine, so live, batch and recorded runs are measured alike."""
    n = rec.n
    acc = Accumulator(1, n)
    live = np.array([True])
    for t in rec.ticks:
        flags = np.frombuffer(t["flags"], np.uint8)
        inside = (flags & 1).astype(bool)[None]
        at_goal = (flags & 4).astype(bool)[None]
        closed = [(0, s, v, d) for s, v, d in t.get("closed", [])]
        acc.update(int(t["tick"]), np.array([t["lcc"]]), at_goal, inside, live, closed)
    if not rec.ticks:
        return RunMetrics(0, n, 0.0, None, 0, np.zeros(0), np.zeros(0))
    return acc.results()[0]
