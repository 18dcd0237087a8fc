"""The world's visibility lists (world.kernel.visible) are the rows of the visibility
matrix exactly, with obstacles, occlusion, walls and in 3-D; routing and perception
from them equal routing and perception from the matrix."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents import params
from world import medium, scenario
from world.engine import BatchEngine
from world.process import _with_visible

CASES = [
    ("field", {"robots_count": 120, "obstacles_count": 40}),
    ("field", {"robots_count": 120, "obstacles_count": 40, "obstacles_occlusion": True}),
    ("rooms", {"robots_count": 80}),  # walls and occlusion
    ("field", {"robots_count": 90, "world_dimension": 3}),
    ("field", {"robots_count": 1}),
]


def _engine(name, over, seed):
    eng = BatchEngine(scenario.load(name, **over), [seed], params.load("lj"), mode="kernel")
    for _ in range(seed % 7):
        eng.step()
    return eng


def _same(eng, rng):
    ids, counts = eng.visible_lists(0, rng)
    want_ids, want_counts = medium.lists_of(eng.visibility(0, rng))
    assert np.array_equal(counts, want_counts)
    assert np.array_equal(ids, want_ids)


@pytest.mark.parametrize("name,over", CASES, ids=[f"{n}-{'-'.join(o)}" for n, o in CASES])
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(1, 10_000), reach=st.sampled_from([0.5, 1.0, 2.5]))
def test_the_lists_are_the_matrix_rows(name, over, seed, reach):
    eng = _engine(name, over, seed)
    _same(eng, reach * eng.sc.sensor_range)


@settings(max_examples=20, deadline=None)
@given(pts=st.lists(st.tuples(st.floats(-300, 300), st.floats(-300, 300)), min_size=2,
                    max_size=60),
       rng=st.floats(1.0, 200.0))
def test_any_points_on_an_open_field(pts, rng):
    eng = _engine("field", {"robots_count": len(pts), "obstacles_count": 0}, 1)
    eng.pos[0] = np.array(pts)
    _same(eng, rng)


@pytest.mark.parametrize("name,over", [("rooms", {"robots_count": 80}),
                                       ("field", {"robots_count": 100, "noise_sensor": 0.1}),
                                       ("field", {"robots_count": 60, "world_dimension": 3})])
def test_the_worlds_perception_and_routing_equal_the_reference(name, over):
    """The world's compiled path (lists, obstacles sensed and robots seen in numba)
    against the reference perception (numpy, from the matrix)."""
    eng = _engine(name, over, 3)
    rng = eng.sc.sensor_range
    lists, matrix = eng.visible_lists(0, rng), eng.visibility(0, rng)
    a, b = _with_visible(eng, lists), eng.perception(0)
    for field in ("robot_id", "robot_rel", "robot_spin", "obstacle_rel", "obstacle_radius",
                  "goal", "velocity"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
        assert getattr(a, field).dtype == getattr(b, field).dtype, field
    outboxes = {k: [{"to": -1, "k": "rules"}, {"to": (k * 7) % eng.N, "k": "rules"}]
                for k in range(0, eng.N, 3)}
    assert medium.route(outboxes, lists) == medium.route(outboxes, matrix)
