"""The operators of the offline EA (thesis §4.2, Figs 4.2 and 4.3), as pure functions.

Every operator takes its randomness as an explicit ``numpy.random.Generator`` so a
generation is a pure function of (EA seed, generation index): that is what makes
``--resume`` give the same result as an unbroken run.

Decisions the thesis leaves open (SPEC §4, DECIDE), each configurable in :class:`EAConfig`:

- sigma is a *fraction of each allele's range* (default 0.1): one absolute sigma cannot
  suit G in [100, 5000] and fr in [0, 1] at once;
- Pm defaults to 1/L (the thesis' "standard mutation rate", §4.2.3);
- the minimised penalty f becomes the selection weight ``1 / (1 + f)``;
- one elite (the best individual) is copied unchanged into the next generation; the
  thesis does not mention elitism, set ``elite = 0`` to turn it off.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class EAConfig:
    """Knobs of the EA. ``pm=None`` means 1/L."""

    population: int = 100
    generations: int = 100
    envs: int = 5
    pm: float | None = None
    sigma: float = 0.1
    crossover: float = 0.7
    elite: int = 1

    def validate(self) -> None:
        if self.population < 2:
            raise ValueError("population must be at least 2")
        if self.generations < 1 or self.envs < 1:
            raise ValueError("generations and envs must be at least 1")
        if self.pm is not None and not 0.0 <= self.pm <= 1.0:
            raise ValueError(f"pm must be in [0, 1], got {self.pm}")
        if not 0.0 <= self.crossover <= 1.0:
            raise ValueError(f"crossover rate must be in [0, 1], got {self.crossover}")
        if not self.sigma > 0.0:
            raise ValueError(f"sigma must be > 0, got {self.sigma}")
        if not 0 <= self.elite < self.population:
            raise ValueError(f"elite must be in [0, population), got {self.elite}")

    def mutation_probability(self, length: int) -> float:
        return 1.0 / length if self.pm is None else self.pm

    def to_dict(self) -> dict:
        return asdict(self)


def random_population(rng: np.random.Generator, size: int, low: np.ndarray,
                      high: np.ndarray) -> np.ndarray:
    """``(size, G)`` genomes uniform within the bounds."""
    return low + rng.random((size, low.size)) * (high - low)


def selection_weights(penalty: np.ndarray) -> np.ndarray:
    """Selection weights ``(P,)`` from minimised penalties ``(P,) >= 0``: ``1 / (1 + f)``."""
    return 1.0 / (1.0 + np.maximum(np.asarray(penalty, dtype=np.float64), 0.0))


def sus(weights: np.ndarray, count: int, r: float) -> np.ndarray:
    """Stochastic universal sampling (Fig 4.3): indices ``(count,)`` of the selected.

    ``count`` equally spaced pointers, offset by ``r`` in [0, 1), over the cumulative
    expected number of offspring ``count * w / sum(w)``. Individual i is selected either
    floor or ceil of its expected count times: the defining property of SUS.
    """
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim != 1 or w.size == 0 or np.any(w < 0) or not np.all(np.isfinite(w)):
        raise ValueError("weights must be a non-empty vector of finite values >= 0")
    total = w.sum()
    expected = np.full(w.size, count / w.size) if total <= 0 else count * w / total
    cumulative = np.cumsum(expected)
    cumulative[-1] = count  # guard the last pointer against rounding
    pointers = r + np.arange(count)
    return np.searchsorted(cumulative, pointers, side="right").clip(0, w.size - 1)


def one_point_crossover(a: np.ndarray, b: np.ndarray, point: int) -> tuple[np.ndarray, np.ndarray]:
    """Two children of parents ``(G,)`` split at ``point`` in [1, G-1]: the tails swap."""
    if not 1 <= point <= a.size - 1:
        raise ValueError(f"crossover point must be in [1, {a.size - 1}], got {point}")
    return (np.concatenate([a[:point], b[point:]]), np.concatenate([b[:point], a[point:]]))


def gaussian_mutation(rng: np.random.Generator, pop: np.ndarray, pm: float, sigma: float,
                      low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Fig 4.2: each allele with probability ``pm`` gets N(0, sigma * range); then clip.

    pop: ``(P, G)``; returns a new array.
    """
    hit = rng.random(pop.shape) < pm
    step = rng.standard_normal(pop.shape)
    out = pop + hit * step * (sigma * (high - low))
    return np.clip(out, low, high)


def next_generation(rng: np.random.Generator, pop: np.ndarray, penalty: np.ndarray,
                    cfg: EAConfig, low: np.ndarray, high: np.ndarray) -> tuple[np.ndarray, int]:
    """Select, recombine and mutate: the next ``(P, G)`` population.

    Returns ``(population, elites)``: the first ``elites`` rows are unchanged copies of
    the best individuals (their penalty need not be re-evaluated: the environments are
    fixed and the engine deterministic).
    """
    p, g = pop.shape
    elites = cfg.elite
    order = np.argsort(penalty, kind="stable")
    chosen = sus(selection_weights(penalty), p - elites, float(rng.random()))
    parents = pop[rng.permutation(chosen)]
    children = parents.copy()
    for i in range(0, len(children) - 1, 2):
        if g > 1 and rng.random() < cfg.crossover:
            point = int(rng.integers(1, g))
            children[i], children[i + 1] = one_point_crossover(parents[i], parents[i + 1], point)
    children = gaussian_mutation(rng, children, cfg.mutation_probability(g), cfg.sigma, low, high)
    return np.concatenate([pop[order[:elites]], children]), elites
