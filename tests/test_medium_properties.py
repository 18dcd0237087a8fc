"""Property tests (hypothesis) for the geometry and the medium."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from world import medium

coord = st.floats(-500.0, 500.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord)


@st.composite
def scene(draw, max_robots=8, max_obstacles=6):
    n = draw(st.integers(2, max_robots))
    m = draw(st.integers(0, max_obstacles))
    pos = np.array(draw(st.lists(point, min_size=n, max_size=n)), dtype=np.float64)
    obs = np.array(draw(st.lists(point, min_size=m, max_size=m)), dtype=np.float64).reshape(m, 2)
    rad = np.array(draw(st.lists(st.floats(1.0, 80.0), min_size=m, max_size=m)), dtype=np.float64)
    rng = draw(st.floats(10.0, 600.0))
    return pos, obs, rad, rng


@settings(max_examples=200, deadline=None)
@given(scene(), st.booleans())
def test_visibility_is_symmetric_and_irreflexive(sc, occlusion):
    pos, obs, rad, rng = sc
    vis = medium.robot_visibility(pos[None], rng, obs[None], rad[None], occlusion)[0]
    assert np.array_equal(vis, vis.T)
    assert not vis.diagonal().any()


@settings(max_examples=200, deadline=None)
@given(scene(), point, st.floats(1.0, 100.0))
def test_an_obstacle_never_adds_visibility(sc, extra, radius):
    pos, obs, rad, rng = sc
    before = medium.robot_visibility(pos[None], rng, obs[None], rad[None], True)[0]
    obs2 = np.vstack([obs, np.array(extra)])
    rad2 = np.append(rad, radius)
    after = medium.robot_visibility(pos[None], rng, obs2[None], rad2[None], True)[0]
    assert not (after & ~before).any()


@settings(max_examples=200, deadline=None)
@given(scene())
def test_range_only_visibility_matches_distance(sc):
    pos, _, _, rng = sc
    vis = medium.robot_visibility(pos[None], rng)[0]
    d = np.sqrt(((pos[:, None, :] - pos[None, :, :]) ** 2).sum(-1))
    want = (d <= rng) & ~np.eye(len(pos), dtype=bool)
    assert np.array_equal(vis, want)


@settings(max_examples=300, deadline=None)
@given(point, point, point)
def test_segment_distance_is_the_minimum_over_the_segment(a, b, c):
    a, b, c = np.array(a), np.array(b), np.array(c)
    d = float(medium.segment_distance(a, b, c))
    t = np.linspace(0.0, 1.0, 2001)[:, None]
    sampled = np.sqrt((((1 - t) * a + t * b - c) ** 2).sum(-1)).min()
    assert d <= sampled + 1e-9
    assert d >= sampled - np.linalg.norm(b - a) / 2000.0 - 1e-9


@settings(max_examples=100, deadline=None)
@given(st.floats(1.0, 50.0), st.floats(60.0, 400.0))
def test_grazing_line_of_sight_is_visible(radius, half):
    # Robots at (-half, r) and (half, r); obstacle of radius r at the origin: minD == r.
    pos = np.array([[-half, radius], [half, radius]])
    obs = np.array([[0.0, 0.0]])
    vis = medium.robot_visibility(pos[None], 3 * half, obs[None], np.array([[radius]]), True)[0]
    assert vis[0, 1] and vis[1, 0]
    # Any deeper and it is blocked.
    pos[:, 1] = radius * 0.999
    vis = medium.robot_visibility(pos[None], 3 * half, obs[None], np.array([[radius]]), True)[0]
    assert not vis[0, 1]


@settings(max_examples=100, deadline=None)
@given(scene())
def test_messages_are_delivered_only_where_visible(sc):
    pos, obs, rad, rng = sc
    vis = medium.robot_visibility(pos[None], rng, obs[None], rad[None], True)
    n = len(pos)
    s, r = np.meshgrid(np.arange(n), np.arange(n))
    ok = medium.deliveries(vis, s.reshape(1, -1), r.reshape(1, -1))[0]
    assert np.array_equal(ok, vis[0][r.ravel(), s.ravel()])


def test_obstacle_sensing_range_is_radius_plus_margin():
    pos = np.array([[[0.0, 0.0]]])
    obs = np.array([[[30.0, 0.0], [30.0 + 1e-9, 0.0], [0.0, 45.0]]])
    rad = np.array([[10.0, 10.0, 25.0]])
    seen = medium.obstacle_visibility(pos, obs, rad, 20.0)[0, 0]
    assert seen.tolist() == [True, False, True]
