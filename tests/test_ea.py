"""EA operators against their definitions (thesis Figs 4.2, 4.3; SPEC §4)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.genome import LJ_SPEC, NEWTONIAN_SPEC
from observer.ea import (
    EAConfig,
    gaussian_mutation,
    next_generation,
    one_point_crossover,
    random_population,
    selection_weights,
    sus,
)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 100.0), min_size=1, max_size=30), st.integers(1, 60),
       st.floats(0.0, 0.999999))
def test_sus_gives_floor_or_ceil_of_expected_counts(weights, count, r):
    w = np.array(weights)
    chosen = sus(w, count, r)
    assert chosen.shape == (count,)
    counts = np.bincount(chosen, minlength=w.size)
    expected = np.full(w.size, count / w.size) if w.sum() <= 0 else count * w / w.sum()
    assert counts.sum() == count
    assert np.all(counts >= np.floor(expected - 1e-9))
    assert np.all(counts <= np.ceil(expected + 1e-9))


def test_sus_zero_weight_never_selected():
    chosen = sus(np.array([0.0, 1.0, 0.0, 3.0]), 8, 0.5)
    assert set(chosen.tolist()) <= {1, 3}
    assert np.bincount(chosen, minlength=4).tolist() == [0, 2, 0, 6]


def test_sus_rejects_bad_weights():
    for bad in (np.array([]), np.array([1.0, -1.0]), np.array([np.nan])):
        with pytest.raises(ValueError):
            sus(bad, 3, 0.1)


def test_selection_weights_order_and_range():
    w = selection_weights(np.array([0.0, 1.0, 9.0]))
    assert w.tolist() == [1.0, 0.5, 0.1]


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 1.0), st.floats(0.01, 5.0))
def test_mutation_clips_to_bounds(seed, pm, sigma):
    rng = np.random.default_rng(seed)
    pop = random_population(rng, 20, NEWTONIAN_SPEC.low, NEWTONIAN_SPEC.high)
    out = gaussian_mutation(rng, pop, pm, sigma, NEWTONIAN_SPEC.low, NEWTONIAN_SPEC.high)
    assert np.all(out >= NEWTONIAN_SPEC.low) and np.all(out <= NEWTONIAN_SPEC.high)
    assert out is not pop


def test_mutation_rate_statistics():
    rng = np.random.default_rng(7)
    pop = np.tile((LJ_SPEC.low + LJ_SPEC.high) / 2, (4000, 1))
    out = gaussian_mutation(rng, pop, 0.1, 0.01, LJ_SPEC.low, LJ_SPEC.high)
    changed = (out != pop).mean()
    # 52,000 Bernoulli(0.1) trials: 5 standard deviations is about 0.0066.
    assert abs(changed - 0.1) < 0.0066
    step = (out - pop) / (0.01 * (LJ_SPEC.high - LJ_SPEC.low))
    moved = step[out != pop]
    assert abs(moved.std() - 1.0) < 0.03 and abs(moved.mean()) < 0.03


def test_mutation_pm_zero_and_one():
    rng = np.random.default_rng(1)
    pop = random_population(rng, 5, LJ_SPEC.low, LJ_SPEC.high)
    assert np.array_equal(gaussian_mutation(rng, pop, 0.0, 0.1, LJ_SPEC.low, LJ_SPEC.high), pop)
    assert np.all(gaussian_mutation(rng, pop, 1.0, 0.1, LJ_SPEC.low, LJ_SPEC.high) != pop)


def test_one_point_crossover_swaps_tails_and_checks_point():
    a, b = np.arange(5.0), -np.arange(5.0) - 1
    c, d = one_point_crossover(a, b, 2)
    assert c.tolist() == [0, 1, -3, -4, -5] and d.tolist() == [-1, -2, 2, 3, 4]
    for point in (0, 5, -1):
        with pytest.raises(ValueError):
            one_point_crossover(a, b, point)


def test_next_generation_keeps_elite_and_bounds():
    rng = np.random.default_rng(3)
    pop = random_population(rng, 10, LJ_SPEC.low, LJ_SPEC.high)
    penalty = np.arange(10.0)[::-1]
    cfg = EAConfig(population=10, elite=2)
    nxt, elites = next_generation(rng, pop, penalty, cfg, LJ_SPEC.low, LJ_SPEC.high)
    assert elites == 2 and nxt.shape == pop.shape
    assert np.array_equal(nxt[0], pop[9]) and np.array_equal(nxt[1], pop[8])
    assert np.all(nxt >= LJ_SPEC.low) and np.all(nxt <= LJ_SPEC.high)


def test_config_validation():
    for bad in (dict(population=1), dict(pm=1.5), dict(crossover=-0.1), dict(sigma=0.0),
                dict(elite=100)):
        with pytest.raises(ValueError):
            EAConfig(**bad).validate()
    assert EAConfig().mutation_probability(13) == pytest.approx(1 / 13)
