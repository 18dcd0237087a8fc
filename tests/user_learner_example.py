"""A user's learner importable by path (``user_learner_example:GOAL_WALK``), for the tests.

Every ``every`` ticks each active robot not at the goal moves one allele of its goal-robot
block (chosen by ``agents.rng``) by N(0, ``sigma`` x the allele's range), clipped to the
law's bounds. It sends nothing. Its per-robot state counts the walks.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from agents import rng
from agents.law_registry import spec_for
from agents.learner_registry import Learner


@dataclass(frozen=True)
class GoalWalkConfig:
    every: int = 10  # ticks between steps
    sigma: float = 0.1  # step sigma, fraction of the allele's range

    @classmethod
    def from_dict(cls, d: dict) -> GoalWalkConfig:
        return cls(**d)


def init(state, cfg):
    """``state.learner["walks"]``: ``(N,)`` int64 steps taken."""
    state.learner = {"walks": np.zeros(state.n, np.int64)}
    return state


def learn(state, p, inbox, tick, cfg):
    """One step of N robots: ``(state, None)`` (no messages)."""
    lc = cfg.learner.settings
    if tick % lc.every:
        return state, None
    sel = p.active & ~p.at_goal
    if not sel.any():
        return state, None
    spec = spec_for(cfg.law)
    cols = spec.indices("gr")
    seed = state.seed[sel] if np.ndim(state.seed) else state.seed
    ids = state.ids[sel]
    u = rng.uniform(seed, ids, tick, rng.PURPOSE["mutation"], 1, extra=64)[:, 0]
    z = rng.normal(seed, ids, tick, rng.PURPOSE["mutation"], 1, extra=65)[:, 0]
    j = cols[np.minimum((u * len(cols)).astype(np.int64), len(cols) - 1)]
    rows = np.nonzero(sel)[0]
    rules = state.rules.copy()
    step = z * lc.sigma * (spec.high[j] - spec.low[j])
    rules[rows, j] = np.clip(rules[rows, j] + step, spec.low[j], spec.high[j])
    state.rules = rules
    state.rules_version = state.rules_version + sel
    state.learner["walks"] = state.learner["walks"] + sel
    return state, None


GOAL_WALK = Learner("goal_walk", init, learn, config_from_dict=GoalWalkConfig.from_dict,
                    config_to_dict=asdict)
NOT_A_LEARNER = 42
