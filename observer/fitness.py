"""The global observer's fitness of a force law (thesis §4.3, eq 4.2): a minimised penalty.

For one run of T permitted steps with N robots:

    R = (w1 * P_collision + w2 * P_nocohesion + w3 * P_notreach) / T

- P_collision: robots inside an obstacle, summed over every step;
- P_nocohesion: ``|neighbours - 6|`` per robot (neighbours within 1.5 R), summed over
  every step and robot (6 = the neighbours of a robot inside a hexagonal lattice);
- P_notreach: added when fewer than 80% of the robots are within 4 R of the goal at the
  end: the number of robots missing from that 80% quota, times T (so it is on the same
  per-step scale as the other two terms and gives a gradient, not a cliff).

The fitness of an individual is the mean of R over the n environment instances.

The five-stage corridor (thesis Ch. 6-7) is scored on the whole task, the same eq 4.2
(docs/physics.md, "The corridor as a training world"): T is every stage's permitted
time (``stages * steps``); the per-step terms count the robots still on the task (a
robot left behind at a stage's close is out of it: it stands still for the rest of the
run and is counted once, by the third term); P_notreach counts the robots missing from
80% "of the robots from the initial swarm" among those that reached the final goal
(``world.stages``: within 4 R at some tick of the last stage). On the field every robot
is on the task at every step, so the field's penalty is the same as ever.
DECIDE (SPEC §4): the weights default to ``w1 = 10000, w2 = 1, w3 = 10``. A robot
crossing an obstacle spends only one to three steps inside it, so with T = 2000 one
collision costs about 5-15, like one robot missing from the goal (10), and a missing
robot costs ten times one missing lattice neighbour. With ``w1 = 10`` (tried first) the
EA happily traded 25 collided robots out of 40 for a tighter lattice.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numba
import numpy as np

from agents.plugins import entry_point, import_path
from observer.metrics import TIME_TO_GOAL_FRACTION
from observer.stepping import Reporter, run_to_end
from world.engine import BatchEngine
from world.scenario import Scenario


@dataclass(frozen=True)
class Weights:
    collision: float = 10000.0
    cohesion: float = 1.0
    notreach: float = 10.0

    def to_dict(self) -> dict:
        return asdict(self)


def evaluate(scenario: Scenario, genomes: np.ndarray, env_seeds: list[int],
             weights: Weights = Weights(), threads: int | None = None) -> np.ndarray:
    """Penalties ``(K, n)`` of genomes ``(K, G)`` on the n environments ``env_seeds``.

    All K x n runs go through one batch engine (environment ``k * n + j`` is genome k on
    environment j); every run's result depends only on its genome and its seed.
    """
    if threads is not None:
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    genomes = np.atleast_2d(np.asarray(genomes, dtype=np.float64))
    k, n = genomes.shape[0], len(env_seeds)
    nrob = scenario.robots_count
    seeds = [int(s) for s in env_seeds] * k
    rules = np.repeat(genomes, n, axis=0)[:, None, :].repeat(nrob, axis=1)  # (K*n, N, G)
    eng = BatchEngine(scenario, seeds, rules)
    return penalties(eng, weights).reshape(k, n)


def penalties(eng: BatchEngine, weights: Weights = Weights()) -> np.ndarray:
    """Eq 4.2's penalty ``(B,)`` of every environment of a fresh engine, run to its end.

    Per step, the robots on the task (``active`` as the step starts) add their
    collisions and their ``|neighbours - 6|``; at the end, the robots that reached the
    goal are counted against 80% of the initial swarm: on the field those within 4 R at
    the last step, in the corridor those that reached the last stage's goal.
    """
    t = penalty_terms(eng)
    return (weights.collision * t["collision"] + weights.cohesion * t["cohesion"]
            + weights.notreach * t["notreach"]) / t["permitted"]


class _Penalties(Reporter):
    """Eq 4.2's collision and cohesion sums ``(B,)``, step by step, over the robots on
    the task (active, in an environment not done)."""

    def __init__(self, eng: BatchEngine) -> None:
        self.eng = eng
        self.collide = np.zeros(eng.B)
        self.cohesion = np.zeros(eng.B)

    def before(self, live: np.ndarray) -> None:
        self.on_task = self.eng.active & live[:, None]  # (B, N)

    def after(self, res, live: np.ndarray) -> None:
        self.collide += (res.inside & self.on_task).sum(axis=1)
        self.cohesion += np.where(self.on_task, np.abs(res.dist_nbrs - 6), 0).sum(axis=1)


def penalty_terms(eng: BatchEngine) -> dict:
    """Eq 4.2's three sums ``(B,)`` unweighted (``collision``, ``cohesion``, ``notreach``,
    the last already times T) and ``permitted`` (T), from a fresh engine run to its end."""
    sc = eng.sc
    terms = _Penalties(eng)
    run_to_end(eng, terms)
    collide, cohesion = terms.collide, terms.cohesion
    permitted = sc.world_steps * sc.world_stages
    quota = math.ceil(TIME_TO_GOAL_FRACTION * eng.N - 1e-9)
    missing = np.maximum(quota - reached(eng), 0) * permitted
    return {"collision": collide, "cohesion": cohesion, "notreach": missing,
            "permitted": permitted}


def reached(eng: BatchEngine) -> np.ndarray:
    """Robots ``(B,)`` that reached the goal when the run ended: on the field within 4 R
    at the last step; in the corridor the survivors of the last stage (a corridor run
    ends with only they active, or with nobody when a stage closed on no arrival)."""
    if eng.sc.world_kind == "field":
        return eng.at_goal.sum(axis=1)
    last = eng.sc.world_stages - 1
    return (eng.active & (eng.stage == last)).sum(axis=1)


# ---------------------------------------------------------------- extension point
# A fitness is ``fn(scenario, genomes (K, G), env_seeds, weights) -> penalties (K, n)``
# (minimised, one per genome and environment, each depending only on its genome and
# its environment's seed). ``daedalus evolve --fitness NAME`` and ``Evolution(fitness=)``
# take a registered name or an importable ``package.module:function``; evolution
# workers are fresh processes, so a fitness they run must be importable by that path or
# registered on import of a module named by an entry point (group ``daedalus.fitness``).
FITNESSES: dict[str, Callable] = {"thesis": evaluate}
ENTRY_POINTS = "daedalus.fitness"


class FitnessError(ValueError):
    """An unknown or unimportable fitness: one line for the user."""


def register_fitness(name: str, fn: Callable) -> Callable:
    """Register ``fn`` as fitness ``name`` (usable as a decorator's target); returns fn."""
    if not isinstance(name, str) or not name.isidentifier():
        raise FitnessError(f"fitness name {name!r}: use a Python identifier")
    if not callable(fn):
        raise FitnessError(f"fitness {name!r} is not callable")
    FITNESSES[name] = fn
    return fn


def get_fitness(name: str) -> Callable:
    """The fitness called ``name``: registered, ``module:function``, or an entry point."""
    if name in FITNESSES:
        return FITNESSES[name]
    if ":" in name:
        fn = import_path(name, "fitness", FitnessError)
        if not callable(fn):
            raise FitnessError(f"fitness {name!r} is not callable")
        return fn
    fn = entry_point(ENTRY_POINTS, name)
    if fn is not None:
        return register_fitness(name, fn)
    raise FitnessError(f"unknown fitness {name!r}; known: {', '.join(sorted(FITNESSES))} "
                       "(or give package.module:function)")


def evaluate_task(task: tuple) -> np.ndarray:
    """Picklable entry point for pools and Dask: ``(scenario, genomes, seeds, weights)``
    and optionally the fitness name (default ``thesis``)."""
    scenario, genomes, seeds, weights, *rest = task
    fn = get_fitness(rest[0] if rest else "thesis")
    if fn is evaluate:
        return evaluate(scenario, genomes, seeds, weights, threads=1)
    out = np.asarray(fn(scenario, genomes, seeds, weights), dtype=np.float64)
    if out.shape != (len(genomes), len(seeds)) or not np.isfinite(out).all():
        raise FitnessError(f"fitness returned shape {out.shape} (expected "
                           f"{(len(genomes), len(seeds))}) or non-finite values")
    return out
