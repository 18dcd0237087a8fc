"""Walls (capsules) in the Maxelbot emulator: ray casting, the Emulator, both CLIs."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from daedalus.cli.emulate import layout_geometry
from firmware_bridge import gp2d12
from firmware_bridge.boards import connect
from firmware_bridge.emulator import (
    Emulator,
    main,
    parse_walls,
    ray_capsule_distances,
    ray_distances,
)

X = np.array([[1.0, 0.0]])
O = np.zeros((1, 2))


def cast(origin, direction, *walls):
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    return ray_capsule_distances(np.array([origin], dtype=np.float64), d[None, :],
                                 np.array(walls, dtype=np.float64).reshape(-1, 5))[0]


# --- unit cases ----------------------------------------------------------------------
def test_ray_hits_the_side():
    # vertical wall at x = 10, 4 thick: its near face is x = 8
    assert cast((0, 0), (1, 0), (10, -20, 10, 20, 4)) == pytest.approx(8.0)
    # at an angle: the face x = 8 reached after 8 / cos(30 deg)
    assert cast((0, 0), (math.cos(math.pi / 6), math.sin(math.pi / 6)),
                (10, -20, 10, 20, 4)) == pytest.approx(8.0 / math.cos(math.pi / 6))
    # a horizontal wall seen from below: face y = 5 - 1
    assert cast((3, 0), (0, 1), (0, 5, 10, 5, 2)) == pytest.approx(4.0)


def test_ray_hits_the_end_cap():
    # head-on along the axis: the cap around (10, 0), radius 2
    assert cast((0, 0), (1, 0), (10, 0, 30, 0, 4)) == pytest.approx(8.0)
    assert cast((40, 0), (-1, 0), (10, 0, 30, 0, 4)) == pytest.approx(8.0)
    # past the end of the side, only the round cap: offset 1 -> sqrt(4 - 1) into the disc
    d = cast((0, 1), (1, 0), (10, 0, 10, -20, 4))
    assert d == pytest.approx(10.0 - math.sqrt(3.0))
    # just beyond the cap: a miss
    assert cast((0, 2.01), (1, 0), (10, 0, 10, -20, 4)) == math.inf


def test_parallel_ray():
    wall = (10, 0, 30, 0, 4)  # sides y = +-2, x in [10, 30]
    assert cast((0, 3), (1, 0), wall) == math.inf  # parallel, outside: misses
    assert cast((0, 1.5), (1, 0), wall) == pytest.approx(10.0 - math.sqrt(4 - 1.5 ** 2))
    assert cast((20, 3), (1, 0), wall) == math.inf  # alongside, never closer than 1 cm


def test_origin_inside_is_zero():
    wall = (0, 0, 20, 0, 6)
    assert cast((10, 2.9), (0, 1), wall) == 0.0  # inside beside the axis, looking out
    assert cast((-2.9, 0), (-1, 0), wall) == 0.0  # inside the end cap
    assert cast((10, 3.0), (0, 1), wall) == 0.0  # on the surface counts as inside
    assert cast((10, 3.1), (0, 1), wall) == math.inf


def test_wall_behind_the_ray_is_inf():
    assert cast((0, 0), (-1, 0), (10, -20, 10, 20, 4)) == math.inf
    assert cast((0, 0), (0, 1), (10, -20, 10, 20, 4)) == math.inf
    assert cast((0, 0), (1, 0), (-10, -20, -10, 20, 4), (5, 5, 6, 6, 1)) == math.inf


def test_zero_length_wall_is_a_circle():
    rng = np.random.default_rng(3)
    origins = rng.uniform(-30, 30, (200, 2))
    ang = rng.uniform(-math.pi, math.pi, 200)
    dirs = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    for x, y, t in [(5.0, 2.0, 8.0), (-3.0, 10.0, 1.0), (0.0, 0.0, 20.0)]:
        caps = ray_capsule_distances(origins, dirs, np.array([[x, y, x, y, t]]))
        circ = ray_distances(origins, dirs, np.array([[x, y, t / 2]]))
        np.testing.assert_allclose(caps, circ, atol=1e-9)
        assert np.isfinite(caps).any() and np.isinf(caps).any()


def test_nearest_of_several_walls_and_empty():
    walls = np.array([[30, -5, 30, 5, 2], [12, -5, 12, 5, 2], [20, -5, 20, 5, 2]], float)
    assert ray_capsule_distances(O, X, walls)[0] == pytest.approx(11.0)
    assert ray_capsule_distances(np.zeros((3, 2)), np.tile(X, (3, 1)),
                                 np.zeros((0, 5))).tolist() == [math.inf] * 3


def test_zero_thickness_wall_is_a_line():
    assert cast((0, 0), (1, 1), (5, -10, 5, 10, 0)) == pytest.approx(5.0 * math.sqrt(2))


# --- property: against a brute-force ray march --------------------------------------
STEP = 0.02
REACH = 250.0
coord = st.floats(-60, 60, allow_nan=False)


def march(origin, d, wall, radius):
    """First sample ``k * STEP`` within ``radius`` of the segment (inf: none in REACH)."""
    t = np.arange(0.0, REACH, STEP)
    p = origin[None, :] + t[:, None] * d[None, :]
    a, b = wall[:2], wall[2:4]
    seg = b - a
    den = seg @ seg
    frac = np.clip((p - a) @ seg / den, 0, 1) if den > 0 else np.zeros(len(t))
    dist = np.linalg.norm(p - (a + frac[:, None] * seg), axis=1)
    idx = np.flatnonzero(dist <= radius)
    return t[idx[0]] if len(idx) else math.inf


@settings(max_examples=300, deadline=None)
@example(x1=6.878493561797051e-64, y1=0.0, x2=0.0, y2=1.0, thick=0.0, point=False,
         ox=6.878493561797051e-64, oy=6.878493561797051e-64, ang=0.0)
@given(x1=coord, y1=coord, x2=coord, y2=coord, thick=st.floats(0, 30),
       point=st.booleans(), ox=st.floats(-100, 100), oy=st.floats(-100, 100),
       ang=st.floats(-math.pi, math.pi))
def test_matches_a_ray_march(x1, y1, x2, y2, thick, point, ox, oy, ang):
    if point:
        x2, y2 = x1, y1
    wall = np.array([x1, y1, x2, y2, thick])
    origin = np.array([ox, oy])
    d = np.array([math.cos(ang), math.sin(ang)])
    exact = ray_capsule_distances(origin[None], d[None], wall[None])[0]
    r = thick / 2
    # no sample inside the capsule comes before the exact hit (and none at all on a miss);
    # "inside" by more than 1e-9: a ray that starts on the surface of a wall of no
    # thickness touches it only in rounding
    assert exact <= march(origin, d, wall, r - 1e-9) + 1e-9
    if exact < REACH - 2 * STEP:
        # the distance along a ray is 1-Lipschitz: the next sample past the hit is within
        # STEP of the surface (a grazing hit may pass between samples of the solid itself)
        assert march(origin, d, wall, r + STEP) <= exact + STEP + 1e-9


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(coord, coord, coord, coord, st.floats(0, 20)), min_size=1,
                max_size=6),
       st.lists(st.tuples(coord, coord, st.floats(-math.pi, math.pi)), min_size=1,
                max_size=6))
def test_vectorized_is_the_min_over_walls(walls, rays):
    walls = np.array(walls)
    rays = np.array(rays)
    origins, dirs = rays[:, :2], np.stack([np.cos(rays[:, 2]), np.sin(rays[:, 2])], 1)
    both = ray_capsule_distances(origins, dirs, walls)
    one = np.array([[ray_capsule_distances(o[None], d[None], w[None])[0] for w in walls]
                    for o, d in zip(origins, dirs)])
    # equal up to rounding: numpy may sum a batch in another order than a single row
    np.testing.assert_allclose(both, one.min(axis=1), rtol=1e-12, atol=1e-12)


# --- the Emulator ----------------------------------------------------------------------
def test_emulator_wall_ahead_reads_nearer_over_the_pty():
    far = [(80.0, 0.0, 10.0)]  # a circle ~60 cm ahead of the front sensors
    wall = (30.0, -40.0, 30.0, 40.0, 4.0)  # a wall across the path, face at x = 28
    readings = {}
    for name, walls in (("without", ()), ("with", (wall,))):
        emu = Emulator(far, walls=walls, watchdog_ms=500)
        path = emu.start()
        transport, _motor, oam = connect("pty:" + path, timeout=0.5, retries=2)
        try:
            readings[name] = oam.read_ir()
            dist = emu.sensor_distances()
        finally:
            transport.close()
            emu.stop()
        readings[name + "_cm"] = dist
    # GP2D12 raw rises as the distance falls: the middle sensors see the wall nearer
    assert (readings["with_cm"][1:3] < readings["without_cm"][1:3]).all()
    assert (readings["with"][1:3] > readings["without"][1:3]).all()
    np.testing.assert_array_equal(readings["with"],
                                  gp2d12.distance_to_raw(readings["with_cm"]))


def test_emulator_walls_validation_and_inside():
    with pytest.raises(ValueError):
        Emulator(walls=[(0, 0, 1, 1, -1)])
    emu = Emulator(walls=[(-50, 0, 50, 0, 60)])  # the robot stands inside the wall
    assert (emu.sensor_distances() == 0).all()
    assert Emulator().walls.shape == (0, 5)


# --- CLIs ------------------------------------------------------------------------------
def test_parse_walls():
    assert parse_walls("0,0,10,0,2; 1,2,3,4,5;") == [(0, 0, 10, 0, 2), (1, 2, 3, 4, 5)]
    assert parse_walls("") == []
    for bad in ("1,2,3,4", "1,2,3,4,x", "1,2,3,4,5,6", "1,2,3,4,-1", "1,2,3,4,nan"):
        with pytest.raises(ValueError, match="wall"):
            parse_walls(bad)


@pytest.mark.parametrize("argv", [["--walls", "0,0,10,0"], ["--walls", "0,0,1,1,a"],
                                  ["--obstacles", "1,2"], ["--pose", "1,2"]])
def test_standalone_cli_rejects_malformed_entries(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("python -m firmware_bridge.emulator: error: bad ")


def test_layout_geometry_scales_walls_like_obstacles():
    at = np.array([10.0, 20.0])
    old = SimpleNamespace(obstacles=np.array([[12.0, 20.0]]), radii=np.array([1.0]))
    obs, walls = layout_geometry(old, at, 0.5)  # before the layout has walls
    assert obs == [(4.0, 0.0, 2.0)] and walls == []
    new = SimpleNamespace(obstacles=old.obstacles, radii=old.radii,
                          walls=np.array([[10.0, 20.0, 20.0, 20.0], [0, 0, 0, 10]]),
                          wall_radius=np.array([0.5, 1.0]))
    obs, walls = layout_geometry(new, at, 0.5)
    assert obs == [(4.0, 0.0, 2.0)]
    assert walls == [(0.0, 0.0, 20.0, 0.0, 2.0), (-20.0, -40.0, -20.0, -20.0, 4.0)]
    empty = SimpleNamespace(obstacles=np.zeros((0, 2)), radii=np.zeros(0),
                            walls=np.zeros((0, 4)), wall_radius=np.zeros(0))
    assert layout_geometry(empty, at, 1.0) == ([], [])
