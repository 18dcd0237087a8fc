"""Tiny runs of every study's one-batch function, summed leaf by leaf: what
tests/test_study_numbers.py holds equal to the numbers recorded before the studies were
moved onto the shared step loop (``observer.stepping``). Run ``python -m
tests.study_numbers`` to print them."""

from __future__ import annotations

import json

import numpy as np

from agents import params
from observer.batch import run_envs
from observer.experiments import culdesac, online, rooms
from observer.fitness import penalty_terms
from world import scenario
from world.engine import BatchEngine


def leaves(x, path: str = "", out: dict | None = None) -> dict:
    """path -> [sum, sum of squares, size] of every numeric leaf (wall times left out);
    strings and None by their text."""
    out = {} if out is None else out
    if isinstance(x, dict):
        for k in sorted(x, key=str):
            if k != "seconds":
                leaves(x[k], f"{path}.{k}", out)
    elif isinstance(x, (list, tuple)) and not (x and all(
            isinstance(v, (int, float)) for v in x)):
        for i, v in enumerate(x):
            leaves(v, f"{path}[{i}]", out)
    elif x is None or isinstance(x, str):
        out[path] = repr(x)
    else:
        a = np.asarray(x, dtype=np.float64).ravel()
        a = a[np.isfinite(a)]
        out[path] = [float(a.sum()), float((a * a).sum()), int(a.size)]
    return out


def studies() -> dict:
    sc = scenario.load("field", robots_count=10, obstacles_count=15, world_steps=150)
    cor = scenario.load("corridor", robots_count=10, world_steps=100)
    learn = next(c for c in online.FIGURES["7.2"] if c.learner != "none")
    grid = culdesac.Grid(ticks=200)
    return {
        "batch": leaves([vars(r) for r in run_envs(sc, params.load("lj"), [1, 2])]),
        "fitness": leaves(penalty_terms(BatchEngine(cor, [3, 4], params.load("lj")))),
        "online": leaves(online.run_curve((learn, [7, 8], 100, 10))),
        "rooms": leaves(rooms.run_curve((rooms.CURVES[1], [9, 10], 120, 10, "rooms", 40))),
        "culdesac": leaves(culdesac.cell_runs(grid.cells()[0], [11, 12], grid)),
    }


if __name__ == "__main__":
    print(json.dumps(studies(), indent=1, sort_keys=True))
