"""A learner of your own: a "goal walk", registered by name and run on the online engine.

Every ``every`` ticks each active robot that has not reached the goal moves one allele of
its goal-robot block (chosen with ``agents.rng``, keyed by seed, robot id and tick, so
the batch engine and agent processes draw the same numbers) by N(0, ``sigma`` x the
allele's range), clipped to the law's bounds. It sends no messages. The learner's
settings are a small dataclass; they cross to agent processes as a map.

``world.online.OnlineEngine`` runs it on B corridor environments at once. Agent
processes resolve it by ``custom_learner:GOAL_WALK`` (with ``examples/`` on PYTHONPATH
and ``DAEDALUS_LEARNERS=custom_learner:GOAL_WALK`` in the agent's environment).

Run: ``.venv/bin/python examples/custom_learner.py [--tiny]``, e.g.::

    .venv/bin/python examples/custom_learner.py --tiny
"""

from __future__ import annotations

import sys
from dataclasses import asdict, dataclass

import numpy as np

from agents import rng
from agents.law_registry import spec_for
from agents.learner_registry import Learner, learner_config, register_learner


@dataclass(frozen=True)
class GoalWalk:
    every: int = 20  # ticks between steps
    sigma: float = 0.05  # step sigma, a fraction of the allele's range


def init(state, cfg):
    """Per-robot arrays of this learner: ``walks (N,)`` int64, the steps taken."""
    state.learner = {"walks": np.zeros(state.n, np.int64)}
    return state


def learn(state, p, inbox, tick, cfg):
    """One step of N robots (``state.rules (N, G)``); returns ``(state, None)``."""
    walk = cfg.learner.settings
    sel = p.active & ~p.at_goal
    if tick % walk.every or not sel.any():
        return state, None
    spec = spec_for(cfg.law)
    cols = spec.indices("gr")
    seed = state.seed[sel] if np.ndim(state.seed) else state.seed  # (N,) in a batch
    u = rng.uniform(seed, state.ids[sel], tick, rng.PURPOSE["mutation"], 1, extra=64)[:, 0]
    z = rng.normal(seed, state.ids[sel], tick, rng.PURPOSE["mutation"], 1, extra=65)[:, 0]
    j = cols[np.minimum((u * len(cols)).astype(np.int64), len(cols) - 1)]  # one allele
    rows = np.nonzero(sel)[0]
    rules = state.rules.copy()
    rules[rows, j] = np.clip(rules[rows, j] + z * walk.sigma * (spec.high[j] - spec.low[j]),
                             spec.low[j], spec.high[j])
    state.rules, state.rules_version = rules, state.rules_version + sel
    state.learner["walks"] = state.learner["walks"] + sel
    return state, None


GOAL_WALK = Learner("goal_walk", init, learn,
                    config_from_dict=lambda d: GoalWalk(**d), config_to_dict=asdict)


def main(tiny: bool) -> None:
    from agents import params
    from world import scenario
    from world.online import OnlineEngine, OnlineSetup

    register_learner(GOAL_WALK)  # "goal_walk" now works wherever a learner name does
    sc = scenario.load("corridor", robots_count=10 if tiny else 20,
                       world_steps=300 if tiny else 600)
    setup = OnlineSetup(params.load("lj"), learner_config("goal_walk", {"every": 10}),
                        "heterogeneous")
    oe = OnlineEngine(sc, [1, 2], setup)
    survivors = []
    while not oe.done.all():
        res = oe.step()
        survivors += [(env, stage, surv) for env, stage, surv, _dmg in res.closed]
    for env, stage, surv in survivors:
        print(f"env {env} goal {stage + 1}: {surv} of {oe.N} survivors")
    print(f"learner {GOAL_WALK.name}: {int(oe.state.learner['walks'].sum())} walks in "
          f"{oe.eng.tick} ticks")


if __name__ == "__main__":
    main("--tiny" in sys.argv[1:])
