"""A study of your own on the experiment layer: does a bigger swarm keep more robots
together? Cells are swarm sizes, paired on the same seeds; one run is measured by a
reporter on the shared step loop; the layer gives means and paired standard errors.

    .venv/bin/python examples/custom_experiment.py          # 20 runs of 20, 40, 60 robots
    .venv/bin/python examples/custom_experiment.py --tiny   # 2 short runs (what the tests run)
"""

from __future__ import annotations

import sys
import tempfile
from functools import partial
from pathlib import Path

import numpy as np

from agents import params
from observer.experiments.layer import Experiment, run, write
from observer.stepping import Reporter, run_to_end
from world import scenario
from world.engine import BatchEngine

STEPS = {"tiny": 60, "full": 1000}


class LargestGroup(Reporter):
    """The largest connected group of each run, as a share of the swarm, at every step."""

    def __init__(self, eng: BatchEngine) -> None:
        self.eng, self.best = eng, np.zeros(eng.B)

    def after(self, res, live) -> None:
        self.best = np.maximum(self.best, np.where(live, res.lcc / self.eng.N, 0.0))


def one_batch(robots: int, seeds: list[int], steps: int = STEPS["full"]) -> dict:
    """The layer's ``run``: one cell (a swarm size) on those seeds."""
    sc = scenario.load("field", robots_count=robots, world_steps=steps)
    eng = BatchEngine(sc, seeds, params.load("lj"))
    group = LargestGroup(eng)
    run_to_end(eng, group)
    return {"largest_group": group.best}


def main(tiny: bool) -> int:
    steps = STEPS["tiny" if tiny else "full"]
    sizes = [10, 20] if tiny else [20, 40, 60]
    exp = Experiment("bigger-swarms", partial(one_batch, steps=steps), curves=sizes,
                     metrics=("largest_group",), baseline=sizes[0], runs=2 if tiny else 20)
    result = run(exp, progress=print)
    for row in result.rows():
        print(row)
    print("written:", *write(result, Path(tempfile.mkdtemp())).values())
    return 0


if __name__ == "__main__":
    sys.exit(main("--tiny" in sys.argv[1:]))
