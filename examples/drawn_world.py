"""A world drawn by hand: a barrier of placed obstacles with one gap, the goal behind it.

Placed obstacles are ``(x, y, r)`` circles (the scenario key ``[obstacles] placed``);
with ``count = 0`` they are the whole world. The same dictionary can be written as a
scenario TOML file and used by every command (``--scenario my.toml``).

    python examples/drawn_world.py --tiny
"""

from __future__ import annotations

import sys

from agents import params
from observer.batch import run_batch
from world import scenario

WIDTH, HEIGHT = 900.0, 700.0


def barrier(gap_y: float, gap: float = 120.0, r: float = 20.0, x: float = 450.0):
    """Circles of radius ``r`` touching along x = ``x``, leaving a ``gap`` at ``gap_y``."""
    out, y = [], r
    while y < HEIGHT:
        if abs(y - gap_y) > gap / 2 + r:
            out.append((x, y, r))
        y += 2 * r
    return tuple(out)


def main(tiny: bool) -> int:
    sc = scenario.load("field", obstacles_count=0, obstacles_placed=barrier(gap_y=350.0),
                       obstacles_keep_out=0.0, robots_count=10 if tiny else 40,
                       world_steps=200 if tiny else 3000)
    runs = run_batch(sc, params.load("lj"), runs=2 if tiny else 20, seed=11)
    reach = sum(r.reachability for r in runs) / len(runs)
    hits = sum(r.collisions for r in runs)
    print(f"{len(sc.obstacles_placed)} placed obstacles; mean reachability {reach:.1f}%, "
          f"collisions {hits} over {len(runs)} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main("--tiny" in sys.argv[1:]))
