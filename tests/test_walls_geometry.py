"""Property tests (hypothesis) for walls: segment geometry, occlusion, kernel twins."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from world import medium
from world.kernel import geometry as kg
from world.kernel.grids import obstacle_grids
from world.kernel.sight import sight_cache
from world.kernel.visible import visibility

coord = st.floats(-500.0, 500.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord)
half = st.floats(0.05, 60.0)


@settings(max_examples=400, deadline=None)
@given(point, point, point, point, half)
def test_kernel_wall_blocking_equals_the_medium(p, q, a, b, h):
    want = bool(medium.wall_blocks(np.array(p), np.array(q), np.array(a), np.array(b),
                                   np.array(h)))
    assert kg.wall_blocks(*p, *q, *a, *b, h) == want


@settings(max_examples=400, deadline=None)
@given(point, point, point)
def test_kernel_nearest_point_equals_the_medium(a, b, c):
    want = medium.nearest_on_segment(np.array(a), np.array(b), np.array(c))
    got = kg.nearest_on_segment(*a, *b, *c)
    assert got == (want[0], want[1])  # bit for bit
    d = kg.point_segment_distance(*a, *b, *c)
    assert d == float(medium.segment_distance(np.array(a), np.array(b), np.array(c)))


@settings(max_examples=300, deadline=None)
@given(point, point, point, point, half, st.floats(0.0, 1.0))
def test_a_wall_blocks_every_sight_line_that_passes_through_it(p, q, a, b, h, t):
    """Sound: a point of the sight line inside the capsule means blocked; a clear line
    keeps every sampled point outside the wall's thickness."""
    p, q, a, b = map(np.array, (p, q, a, b))
    blocked = bool(medium.wall_blocks(p, q, a, b, np.array(h)))
    x = p + t * (q - p)
    if float(medium.segment_distance(a, b, x)) < h * (1 - 1e-9):
        assert blocked
    if not blocked:
        samples = p + np.linspace(0.0, 1.0, 101)[:, None] * (q - p)
        assert (medium.segment_distance(a[None], b[None], samples) >= h * (1 - 1e-9)).all()


@settings(max_examples=300, deadline=None)
@given(point, point, point, half)
def test_a_zero_length_wall_is_a_disc(p, q, c, h):
    p, q, c = map(np.array, (p, q, c))
    # a sight line that grazes the disc's rim is decided by the last bit of two different
    # formulas (found: a segment ending 0.05 - 2e-16 from a disc of radius 0.05)
    assume(abs(float(medium.segment_distance(p, q, c)) - h) > 1e-9 * h)
    wall = bool(medium.wall_blocks(p, q, c, c, np.array(h)))
    disc = not bool(medium.line_of_sight(p, q, c[None], np.array([h])))
    assert wall == disc


@st.composite
def walled_scene(draw):
    n = draw(st.integers(2, 9))
    w = draw(st.integers(1, 5))
    pos = np.array(draw(st.lists(point, min_size=n, max_size=n)), dtype=np.float64)
    walls = np.array(draw(st.lists(st.tuples(coord, coord, coord, coord), min_size=w,
                                   max_size=w)), dtype=np.float64)
    halves = np.array(draw(st.lists(half, min_size=w, max_size=w)), dtype=np.float64)
    return pos, walls, halves, draw(st.floats(10.0, 600.0))


@settings(max_examples=200, deadline=None)
@given(walled_scene())
def test_kernel_visibility_with_walls_equals_the_medium(scene):
    pos, walls, halves, rng = scene
    want = medium.robot_visibility(pos[None], rng, None, None, True, walls[None],
                                   halves[None])[0]
    assert np.array_equal(want, want.T) and not want.diagonal().any()
    obs, rad = np.zeros((0, 2)), np.zeros(0)
    cells, items, meta = obstacle_grids(obs[None], rad[None], 100.0, rng)
    for cell, reach in ((37.0, rng), (500.0, rng), (20.0, rng / 2)):  # grid, and brute
        wg = kg.wall_grids(walls[None], halves[None], cell, reach)
        scene = (obs, rad, cells[0], items[0], meta[0], walls, halves, *(g[0] for g in wg))
        got = visibility(pos, scene, rng, True, *(c[0] for c in sight_cache(1, 1, 2, False)),
                         20.0)
        assert np.array_equal(got, want)
        cache = [c[0] for c in sight_cache(1, len(pos), 2, True)]
        for _ in range(2):  # with certificates: made, then reused at the same positions
            got = visibility(pos, scene, rng, True, *cache, 20.0)
            assert np.array_equal(got, want)


@settings(max_examples=200, deadline=None)
@given(walled_scene(), point, point, half)
def test_a_wall_never_adds_visibility(scene, a, b, h):
    pos, walls, halves, rng = scene
    before = medium.robot_visibility(pos[None], rng, None, None, True, walls[None],
                                     halves[None])[0]
    walls2 = np.vstack([walls, np.array([*a, *b])])
    after = medium.robot_visibility(pos[None], rng, None, None, True, walls2[None],
                                    np.append(halves, h)[None])[0]
    assert not (after & ~before).any()


@settings(max_examples=200, deadline=None)
@given(walled_scene(), st.floats(5.0, 300.0), st.floats(1.0, 200.0))
def test_a_cell_lists_every_wall_within_reach(scene, cell, reach):
    """The wall grid is sound: every wall whose capsule comes within ``reach`` of a
    point is in the list of the point's cell, and each list is ascending."""
    pos, walls, halves, _ = scene
    cells, items, meta = kg.wall_grids(walls[None], halves[None], cell, reach)
    x0, y0, c, nx, ny, _ = meta[0]
    for p in pos:
        gx = min(max(int((p[0] - x0) / c), 0), int(nx) - 1)
        gy = min(max(int((p[1] - y0) / c), 0), int(ny) - 1)
        k = gy * int(nx) + gx
        listed = items[0, cells[0, k]:cells[0, k + 1]].tolist()
        assert listed == sorted(listed)
        d = medium.segment_distance(walls[:, 0:2], walls[:, 2:4], p[None, :]) - halves
        assert set(np.nonzero(d <= reach)[0].tolist()) <= set(listed)
