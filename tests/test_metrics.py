"""The performance module against hand-made runs, and the graph primitive against the kernel."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from observer.metrics import Accumulator, aggregate
from world.kernel.grids import connectivity
from world.metrics_core import connectivity_stats


def test_accumulator_definitions():
    acc = Accumulator(1, 10)
    live = np.array([True])
    at_goal = np.zeros((1, 10), bool)
    inside = np.zeros((1, 10), bool)
    inside[0, 3] = True
    acc.update(1, np.array([10]), at_goal, inside, live)
    at_goal[0, :7] = True
    acc.update(2, np.array([6]), at_goal, np.zeros((1, 10), bool), live)
    at_goal[0, :8] = True
    acc.update(3, np.array([9]), at_goal, np.zeros((1, 10), bool), live)
    (r,) = acc.results()
    assert r.collisions == 1
    assert r.connectivity == 6
    assert r.reachability == 80.0
    assert r.time_to_goal == 3
    assert list(r.at_goal_series) == [0.0, 70.0, 80.0]


def test_time_to_goal_none_when_never_80_percent():
    acc = Accumulator(1, 5)
    at = np.zeros((1, 5), bool)
    at[0, :3] = True
    acc.update(1, np.array([5]), at, np.zeros((1, 5), bool), np.array([True]))
    (r,) = acc.results()
    assert r.time_to_goal is None
    agg = aggregate([r, r])
    assert agg["time_to_goal"] is None and agg["reachability"]["mean"] == 60.0


def test_connectivity_stats_components():
    pos = np.array([[0, 0], [70, 0], [140, 0], [400, 0], [470, 0], [1000, 0]], float)
    counts, lcc = connectivity_stats(pos, np.ones(6, bool), 75.0)
    assert lcc == 3
    assert counts.tolist() == [1, 2, 1, 1, 1, 0]
    active = np.array([True, False, True, True, True, True])
    _, lcc = connectivity_stats(pos, active, 75.0)
    assert lcc == 2


def test_reachability_ever_counts_robots_that_left_the_goal():
    """End reachability counts the last step; ``reachability_ever`` any step."""
    acc = Accumulator(1, 4)
    lcc, inside, live = np.array([4]), np.zeros((1, 4), bool), np.array([True])
    acc.update(1, lcc, np.array([[True, True, False, False]]), inside, live)
    acc.update(2, lcc, np.array([[False, True, True, False]]), inside, live)
    acc.update(3, lcc, np.array([[False, True, True, False]]), inside, np.array([False]))
    (run,) = acc.results()
    assert run.reachability == 50.0 and run.reachability_ever == 75.0
    assert aggregate([run])["reachability_ever"]["mean"] == 75.0


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 60), st.integers(2, 3), st.floats(5.0, 400.0), st.integers(0, 2**31 - 1),
       st.floats(0.0, 1.0))
def test_the_grid_connectivity_equals_the_reference(n, dim, spread, seed, inactive):
    """The world's O(N k) grid twin (``kernel_grids.connectivity``) gives the reference's
    neighbour counts and largest component exactly, points on the range boundary,
    duplicates and inactive robots included."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, spread, (n, dim))
    if n > 3:  # exact ties: a pair at exactly the range, and a duplicate point
        pos[1] = pos[0]
        pos[2] = pos[0]
        pos[2, 0] += 75.0
    active = rng.uniform(size=n) >= inactive * 0.5
    want_counts, want_lcc = connectivity_stats(pos, active, 75.0)
    got_counts, got_lcc = connectivity(pos, active, 75.0)
    assert got_counts.tolist() == want_counts.tolist() and got_lcc == want_lcc
