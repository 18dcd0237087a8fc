"""The compiled kernels of the batch engine (numba), one module per job.

- ``step``: the fused step, B environments over threads, each robot's whole tick
  (medium, controller, body) in one pass;
- ``wide``: the same step for one large environment, its robots over threads;
- ``laws``: the force laws and every piece of the steps that calls one (a user's law
  gets this module and the steps compiled again with its magnitude: ``factory``);
- ``neighbours``: whom a robot considers (robots within reach, obstacles and walls near);
- ``sensing``: what it senses (noisy offsets, whom it saw, lines of sight);
- ``motion``: the controller, the move and the contacts;
- ``visible``: who perceives whom, as a matrix or as per-robot lists (the world's path);
- ``sight``: the line-of-sight certificates reused across steps;
- ``geometry``, ``grids``, ``walls``: distances, the cell grids, the walls' near lists;
- ``rng``: the counter-based random numbers;
- ``cache``: numba's on-disk cache kept in step with these sources;
- ``choice``: which step ``kernel_step="auto"`` runs, measured on the engine's own steps;
- ``factory``: the steps for a user's force law.

Importing the package empties numba's cache of all of them once when any source changed
(``cache.drop_stale``), before any is loaded.
"""

from __future__ import annotations

from world.kernel import (
    cache,
    geometry,
    grids,
    laws,
    motion,
    neighbours,
    rng,
    sensing,
    sight,
    step,
    visible,
    walls,
    wide,
)

cache.drop_stale([geometry, grids, laws, motion, neighbours, rng, sensing, sight, step,
                  visible, walls, wide], step.fused_step)
