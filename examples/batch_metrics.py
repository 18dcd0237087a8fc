"""Run a batch of worlds from Python and read the thesis' four metrics.

    .venv/bin/python examples/batch_metrics.py            # 10 runs of the offline field, 40 robots
    .venv/bin/python examples/batch_metrics.py --tiny     # 2 short runs (what the tests run)
"""

from __future__ import annotations

import sys

from agents import params
from observer.batch import run_batch
from observer.metrics import aggregate
from world import scenario


def main(tiny: bool) -> int:
    # Any scenario knob (`daedalus scenarios` lists them) is a keyword: section_key=value.
    sc = scenario.load("field", robots_count=10 if tiny else 40,
                       world_steps=100 if tiny else 2000)
    rules = params.load("lj")  # the shipped evolved LJ set, shape (G,)
    runs = run_batch(sc, rules, runs=2 if tiny else 10, seed=7)
    for r in runs:
        print(f"collisions {r.collisions}, connectivity {r.connectivity}, "
              f"reachability {r.reachability:.1f}%, time to goal {r.time_to_goal}")
    agg = aggregate(runs)
    print(f"mean reachability {agg['reachability']['mean']:.1f}% over {len(runs)} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main("--tiny" in sys.argv[1:]))
