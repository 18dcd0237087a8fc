"""The mutation operators of DAEDALUS (thesis Fig 4.2, §6.4.1, §7.6): a block of a
robot's rules mutated at its rate, the swarm's starting rules, the rate schemes.

Every draw is keyed by (seed, robot id, tick, purpose) (``agents.rng``), so a robot's
mutation is the same in the batch engine and in its own process.
"""

from __future__ import annotations

import numpy as np

from agents import rng
from agents.law_registry import spec_for

MUTATION_READINGS = ("range", "per-allele")
BOUNDS = ("clip", "reflect")
HETEROGENEOUS_RATES = (0.01, 0.03, 0.05, 0.07, 0.09)
_MUT_EXTRA = {"or": 1, "rr": 2, "gr": 3, "init": 0}


def mutate_block(rules: np.ndarray, law: int, block: str, rate, seed, ids, tick: int,
                 extra: int = 0, reading: str = "range", allele_sigma: float = 0.1,
                 bounds: str = "clip") -> np.ndarray:
    """Rules ``(K, G)`` with ``block`` ("or", "rr", "gr" or "all") mutated at ``rate``
    (``(K,)`` or scalar), keyed by (seed, id, tick).

    reading "range": every allele of the block gets N(0, rate x its range);
    "per-allele" (Fig 4.2): each allele, with probability ``rate``, gets
    N(0, allele_sigma x its range). Then Fig 4.2's "boundary checking" under
    ``bounds``: "clip" to the thesis bounds (the offline EA's), or "reflect" a value
    past a bound back inside by as much as it overshot (then clip, for a step longer
    than the range)."""
    spec = spec_for(law)
    cols = np.arange(spec.size) if block == "all" else spec.indices(block)
    key_extra = _MUT_EXTRA.get(block, 0) + 8 * extra
    z = rng.normal(seed, ids, tick, rng.PURPOSE["mutation"], spec.size, extra=key_extra)
    rate = np.asarray(rate, np.float64).reshape(-1, 1)
    if reading == "per-allele":
        # the allele draws: extras 4..7 (+ 8 k), never the normals' 0..3 (+ 8 k)
        u = rng.uniform(seed, ids, tick, rng.PURPOSE["mutation"], spec.size,
                        extra=key_extra + 4)
        step = np.where(u < rate, z * (allele_sigma * (spec.high - spec.low)), 0.0)
    elif reading == "range":
        step = z * (rate * (spec.high - spec.low))
    else:
        raise ValueError(f"mutation reading must be one of {MUTATION_READINGS}, got {reading!r}")
    out = rules.copy()
    out[:, cols] = bounded(rules[:, cols] + step[:, cols], spec.low[cols], spec.high[cols],
                           bounds)
    return out


def bounded(x: np.ndarray, low: np.ndarray, high: np.ndarray, how: str = "clip") -> np.ndarray:
    """``x (K, C)`` brought inside ``[low, high] (C,)``: clipped, or reflected at the
    bound it crossed (and clipped after, should the reflection overshoot the other)."""
    if how == "reflect":
        x = np.where(x < low, 2.0 * low - x, x)
        x = np.where(x > high, 2.0 * high - x, x)
    elif how != "clip":
        raise ValueError(f"mutation bounds must be one of {BOUNDS}, got {how!r}")
    return np.clip(x, low, high)


def initial_rules(base: np.ndarray, law: int, seed: int, n: int, rate: float = 0.01,
                  reading: str = "range", allele_sigma: float = 0.1) -> np.ndarray:
    """Each robot's starting rules ``(N, G)``: the base law mutated at ``rate`` (§6.4.1),
    under the mutation ``reading`` of :func:`mutate_block`."""
    rules = np.broadcast_to(np.asarray(base, np.float64), (n, base.size)).copy()
    if rate <= 0:
        return rules
    spec = spec_for(law)
    z = rng.normal(seed, np.arange(n), 0, rng.PURPOSE["init_rules"], spec.size)
    if reading == "per-allele":
        u = rng.uniform(seed, np.arange(n), 0, rng.PURPOSE["init_rules"], spec.size, extra=1)
        step = np.where(u < rate, z * (allele_sigma * (spec.high - spec.low)), 0.0)
        return np.clip(rules + step, spec.low, spec.high)
    if reading != "range":
        raise ValueError(f"mutation reading must be one of {MUTATION_READINGS}, got {reading!r}")
    return np.clip(rules + z * (rate * (spec.high - spec.low)), spec.low, spec.high)


def mutation_rates(n: int, scheme: str | float) -> np.ndarray:
    """``(N,)`` rates: a number (homogeneous) or "heterogeneous" (five equal groups)."""
    if isinstance(scheme, str):
        if scheme != "heterogeneous":
            raise ValueError(f"mutation scheme must be a rate or 'heterogeneous', got {scheme!r}")
        groups = (np.arange(n) * len(HETEROGENEOUS_RATES)) // n
        return np.array(HETEROGENEOUS_RATES)[groups]
    return np.full(n, float(scheme))
