"""A force law of your own: a clamped spring, registered by name and run in a batch.

With the project's sign convention (positive = repulsive), ``F = k (D - r)`` pushes a
robot away when it is closer than the desired distance D and pulls it in when it is
farther, clamped to ``±fmax`` of its interaction block. Its genome
is two alleles per block (``k``, ``fmax``) and the friction: 7 alleles.

The batch engine runs a law on its reference path (plain numpy), or, given ``kernel``
(a numba ``@njit`` scalar twin of the magnitude, the same expressions in the same
order), in a compiled batch kernel built for it: the first use on a machine compiles
for about a minute (``world.kernel.factory``), then it runs at the built-ins' speed and
equals the reference bit for bit (``--kernel`` below checks it).
``[controller] law = "custom_law:SPRING"`` in a scenario file names this law by import
path (run with ``examples/`` on PYTHONPATH), and agent processes resolve it the same way
(they run the reference path).

Run: ``.venv/bin/python examples/custom_law.py [--tiny] [--kernel]``, e.g.::

    .venv/bin/python examples/custom_law.py --tiny
"""

from __future__ import annotations

import sys

import numba
import numpy as np

from agents.law_registry import ForceLaw, register_law


def spring(genome: np.ndarray, base: int, r: np.ndarray, desired: np.ndarray) -> np.ndarray:
    """Signed magnitude ``(...)`` of the block at ``base``: ``k (D - r)`` clamped to fmax.

    genome: ``(..., 7)``; r, desired: ``(...)`` world units, r > 0.
    """
    k, fmax = genome[..., base], genome[..., base + 1]
    f = k * (desired - r)
    return np.minimum(np.maximum(f, -fmax), fmax)


@numba.njit(cache=True)
def spring_kernel(g: np.ndarray, base: int, r: float, desired: float) -> float:
    """The scalar twin of :func:`spring` for the compiled batch kernel: g ``(7,)``."""
    f = g[base] * (desired - r)
    return min(max(f, -g[base + 1]), g[base + 1])


SPRING = ForceLaw(
    name="spring",
    alleles=(("k", 0.001, 1.0), ("fmax", 0.5, 5.0)),  # per block; fmax last
    pair_magnitude=spring,
    #                  k_r  fmax_r  k_o  fmax_o  k_g  fmax_g  fr
    default_rules=np.array([0.05, 2.0, 0.5, 5.0, 0.05, 1.0, 0.1]),
)


def main(tiny: bool, kernel: bool) -> None:
    from dataclasses import replace

    from agents import params
    from observer.batch import run_batch
    from observer.metrics import aggregate
    from world import scenario
    from world.engine import BatchEngine

    law = register_law(replace(SPRING, kernel=spring_kernel) if kernel else SPRING)
    sc = scenario.load("field", controller_law="spring", robots_count=8 if tiny else 20,
                       obstacles_count=20, world_steps=60 if tiny else 400)
    rules = params.load("spring")  # the law's default_rules
    runs = run_batch(sc, rules, runs=2 if tiny else 4, seed=1)
    agg = aggregate(runs)
    print(f"law {law.name} (id {law.id}, {law.spec.size} alleles): "
          f"reachability {agg['reachability']}, collisions {agg['collisions']}")
    if kernel:  # the compiled kernel against the reference path, same seeds
        engines = [BatchEngine(sc, [1, 2], rules, mode=m) for m in ("kernel", "reference")]
        for _ in range(sc.world_steps):
            for e in engines:
                e.step()
        same = all((engines[0].pos == engines[1].pos).ravel())
        print(f"compiled kernel equals the reference bit for bit: {same}")
        if not same:
            sys.exit(1)


if __name__ == "__main__":
    main("--tiny" in sys.argv[1:], "--kernel" in sys.argv[1:])
