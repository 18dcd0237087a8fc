"""The cost of one evaluation (one genome on one environment) of a training world, and
the thesis-shaped budget that fits in a given time (docs/physics.md, "The budget rule").

Each world is timed in its own process, all of them at once (the controls evolve side
by side, one worker each), on the EA's own batch: ``genomes`` genomes (half random, the
rest the shipped LJ sets) on ``envs`` environments through ``observer.fitness.evaluate``
on one thread, after a warm-up call that fills numba's cache.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import time

THESIS = {"population": 100, "generations": 100, "envs": 50}  # seed line 1187
SHIPPED = ("lj-large-clear", "lj-large", "lj-evolved", "lj-occluded", "lj-handset")
WORLDS = (("corridor, no occlusion (Fig 6.4)", "corridor", {"obstacles_occlusion": False}),
          ("corridor, occlusion (Fig 7.2)", "corridor", {"obstacles_occlusion": True}))


def _time_world(task: tuple) -> dict:
    """``(name, overrides, envs, seed)``: seconds per evaluation on that world."""
    name, over, envs, seed = task
    import numpy as np

    from agents import params, rng
    from agents.law_registry import spec_for
    from observer.ea import random_population
    from observer.fitness import evaluate
    from world import scenario

    sc = scenario.load(name, controller_law="lj", **over)
    spec = spec_for("lj")
    pop = random_population(rng.generator(seed, 0, rng.PURPOSE["ea_init"]), len(SHIPPED),
                            spec.low, spec.high)
    genomes = np.vstack([pop] + [params.load("lj", s) for s in SHIPPED])
    seeds = [rng.derive_seed(seed, j, rng.PURPOSE["probe"]) for j in range(envs)]
    evaluate(scenario.load(name, controller_law="lj", world_steps=5, **over), genomes[:1],
             seeds[:1], threads=1)  # compile or load the kernel outside the timing
    t0 = time.perf_counter()
    evaluate(sc, genomes, seeds, threads=1)
    seconds = time.perf_counter() - t0
    return {"evaluations": len(genomes) * envs, "seconds": seconds,
            "seconds_per_evaluation": seconds / (len(genomes) * envs)}


def thesis_shape(cost: float, budget_s: float, workers: int) -> dict:
    """The largest P with ``P^3 / 2 x cost <= budget_s x workers``: P individuals, P
    generations, P / 2 environments (the thesis' 100, 100, 50 scaled by one factor)."""
    p = max(2, math.floor((2.0 * budget_s * workers / cost) ** (1.0 / 3.0)))
    while p > 2 and p ** 3 / 2.0 * cost > budget_s * workers:
        p -= 1
    full = THESIS["population"] * THESIS["generations"] * THESIS["envs"] * cost
    return {"population": p, "generations": p, "envs": max(1, p // 2),
            "estimated_s": round(p * p * max(1, p // 2) * cost / workers, 1),
            "thesis_budget_core_s": round(full, 1),
            "thesis_generation_core_s": round(full / THESIS["generations"], 1)}


def bench_evaluation(envs: int = 18, budget_s: float = 3600.0, seed: int = 9,
                     report=print) -> dict:
    """Time every world of :data:`WORLDS` at once, one process each; the budget rule."""
    tasks = [(name, over, envs, seed) for _, name, over in WORLDS]
    report(f"timing {len(tasks)} training worlds side by side, {len(SHIPPED) * 2} genomes "
           f"x {envs} environments each ...")
    ctx = mp.get_context("spawn")
    with ctx.Pool(len(tasks)) as pool:
        timed = pool.map(_time_world, tasks)
    rows = []
    for (label, name, over), t in zip(WORLDS, timed):
        shape = thesis_shape(t["seconds_per_evaluation"], budget_s, 1)
        rows.append({"world": label, "scenario": name, "overrides": over, **t, "budget": shape})
        report(f"{label}: {t['seconds_per_evaluation']:.3f} core-s per evaluation; in "
               f"{budget_s / 60:.0f} min on one worker: population {shape['population']}, "
               f"{shape['generations']} generations, {shape['envs']} environments; the "
               f"thesis' budget {shape['thesis_budget_core_s'] / 3600:.1f} core-hours "
               f"({shape['thesis_generation_core_s']:.0f} core-s a generation)")
    return {"envs": envs, "genomes": 2 * len(SHIPPED), "budget_s": budget_s, "workers": 1,
            "rule": "P^3 / 2 x cost <= budget_s x workers (docs/physics.md)", "worlds": rows}
