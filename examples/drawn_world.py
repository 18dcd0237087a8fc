"""Worlds drawn by hand: a barrier with one gap and the goal behind it, drawn twice,
as placed obstacles and as walls.

Placed obstacles are ``(x, y, r)`` circles (the scenario key ``[obstacles] placed``);
walls are ``(x1, y1, x2, y2, thickness)`` segments (``[walls] segments``; a PNG map
works too: ``[walls] map``). With ``count = 0`` they are the whole world. The same
settings can be written as a scenario TOML file and used by every command
(``--scenario my.toml``; docs/worlds.md).

    .venv/bin/python examples/drawn_world.py --tiny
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


def wall_with_door(gap_y: float, gap: float = 120.0, thickness: float = 10.0,
                   x: float = 450.0):
    """Two wall segments along x = ``x`` leaving a door ``gap`` wide at ``gap_y``."""
    return ((x, 0.0, x, gap_y - gap / 2, thickness),
            (x, gap_y + gap / 2, x, HEIGHT, thickness))


def main(tiny: bool) -> int:
    common = dict(obstacles_count=0, obstacles_keep_out=0.0, obstacles_occlusion=True,
                  robots_count=10 if tiny else 40, world_steps=200 if tiny else 3000)
    worlds = {
        f"{len(barrier(350.0))} placed obstacles":
            scenario.load("field", obstacles_placed=barrier(gap_y=350.0), **common),
        "2 walls": scenario.load("field", walls_segments=wall_with_door(350.0), **common),
    }
    for label, sc in worlds.items():
        runs = run_batch(sc, params.load("lj"), runs=2 if tiny else 20, seed=11)
        reach = sum(r.reachability for r in runs) / len(runs)
        hits = sum(r.collisions for r in runs)
        print(f"{label}: mean reachability {reach:.1f}%, collisions {hits} over "
              f"{len(runs)} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main("--tiny" in sys.argv[1:]))
