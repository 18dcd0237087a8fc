"""Evolve a force law with a fitness of your own.

A fitness maps ``(scenario, genomes (K, G), env_seeds, weights)`` to penalties
``(K, n)`` (minimised). This one counts only collisions and robots that did not reach
the goal: no lattice term. It is registered by name for this process; from the command
line, give its import path (evolution workers are fresh processes that import it)::

    PYTHONPATH=examples daedalus evolve --fitness custom_fitness:no_lattice ...

    .venv/bin/python examples/custom_fitness.py --tiny
"""

from __future__ import annotations

import sys
import tempfile

import numpy as np

from observer.ea import EAConfig
from observer.evaluators import make_evaluator
from observer.evolution import Evolution
from observer.fitness import register_fitness
from world.engine import BatchEngine


def no_lattice(scenario, genomes, env_seeds, weights):
    """Collisions plus robots missing at the end, per genome (rows) and environment."""
    genomes = np.atleast_2d(genomes)
    k, n, nrob = len(genomes), len(env_seeds), scenario.robots_count
    rules = np.repeat(genomes, n, axis=0)[:, None, :].repeat(nrob, axis=1)  # (K*n, N, G)
    eng = BatchEngine(scenario, [int(s) for s in env_seeds] * k, rules)
    collisions = np.zeros(k * n)
    while not eng.done.all():
        live = ~eng.done
        res = eng.step()
        collisions += np.where(live, res.inside.sum(axis=1), 0)
    missing = nrob - eng.at_goal.sum(axis=1)
    return (collisions + 10.0 * missing).reshape(k, n)


register_fitness("no_lattice", no_lattice)


def main(tiny: bool) -> int:
    cfg = EAConfig(population=4 if tiny else 40, generations=2 if tiny else 30,
                   envs=1 if tiny else 3)
    over = {"robots_count": 8, "world_steps": 150} if tiny else {}
    print(f"evolving {cfg.population} genomes for {cfg.generations} generations "
          "(the first one also compiles the kernels when their cache is cold)",
          flush=True)

    def progress(h: dict) -> None:  # one line per generation, as it ends
        print(f"  generation {h['generation']}/{cfg.generations}: best {h['best']:.2f}, "
              f"mean {h['mean']:.2f} ({h['seconds']:.1f} s)", flush=True)

    with tempfile.TemporaryDirectory() as out:
        ev = Evolution(out, "lj", cfg, seed=3, overrides=over, fitness="no_lattice")
        state = ev.run(make_evaluator(workers=1), progress=progress)
    print(f"best penalty {state.best_penalty:.2f} after {state.generation} generations")
    print("best genome", np.round(state.best, 3).tolist())
    return 0


if __name__ == "__main__":
    sys.exit(main("--tiny" in sys.argv[1:]))
