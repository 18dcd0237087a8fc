"""Line-of-sight certificates (world.kernel.sight): a reused answer is the reference's.

Property (hypothesis): in a scene of discs and walls, the certified test decides as
``world.medium.line_of_sight``, and after both ends move anywhere within the certified
margin the reference still gives the certified answer. Engine: a run with certificates
equals one without them bit for bit, with sensor noise (each pair visited from both
ends) and with positions changed from outside between steps.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from agents import params
from world import medium, scenario
from world.engine import BatchEngine
from world.kernel import sight as kernel_sight
from world.kernel.geometry import wall_grids
from world.kernel.grids import obstacle_grids
from world.kernel.walls import _near_walls, _near_width

WREACH = 100.0  # sight lines here are at most this long
coord = st.floats(-200.0, 200.0, allow_nan=False, allow_infinity=False)
disc = st.tuples(coord, coord, st.floats(1.0, 40.0))
wall = st.tuples(coord, coord, coord, coord, st.floats(0.5, 20.0))
unit = st.floats(0.0, 1.0)
angle = st.floats(0.0, 2 * math.pi)


def _scene(discs, walls):
    obs = np.array([d[:2] for d in discs], float).reshape(-1, 2)
    rad = np.array([d[2] for d in discs], float)
    wseg = np.array([w[:4] for w in walls], float).reshape(-1, 4)
    whalf = np.array([w[4] / 2 for w in walls], float)
    ogrid = obstacle_grids(obs[None], rad[None], 45.0, WREACH + 40.0)
    wgrid = wall_grids(wseg[None], whalf[None], WREACH, WREACH)
    return obs, rad, wseg, whalf, [g[0] for g in ogrid], [g[0] for g in wgrid]


def _test(pos, scene, cache, cap):
    obs, rad, wseg, whalf, (oc, oi, om), (wc, wi, wm) = scene
    cnt = np.zeros(2, np.int64)
    width = _near_width(wc, wseg.shape[0], True)
    items = np.zeros((2, width), np.int64)
    if wseg.shape[0]:
        _near_walls(pos, 2, wseg, whalf, wc, wi, wm, True, WREACH, cnt, items,
                    np.zeros((2, width, 2)))
    return kernel_sight.sight_blocked(pos, 0, 1, (obs, rad, oc, oi, om), wseg, whalf, cnt,
                                      items, WREACH, *cache, cap)


def _reference(pos, scene):
    obs, rad, wseg, whalf = scene[:4]
    return not bool(medium.line_of_sight(pos[0], pos[1], obs, rad, wseg, whalf))


@settings(max_examples=400, deadline=None)
@given(st.lists(disc, max_size=6), st.lists(wall, max_size=5), coord, coord, unit, angle,
       st.floats(0.0, 40.0), unit, angle, unit, angle)
def test_a_certified_answer_holds_wherever_the_ends_stay_within_the_margin(
        discs, walls, x, y, length, heading, cap, u1, a1, u2, a2):
    scene = _scene(discs, walls)
    pos = np.array([[x, y], [x + WREACH * length * math.cos(heading),
                             y + WREACH * length * math.sin(heading)]])
    state, margin2, at = kernel_sight.sight_cache(1, 2, 2, True)
    cache = (state[0], margin2[0], at[0])
    assert _test(pos, scene, cache, cap) == _reference(pos, scene)
    if state[0, 0, 1] == 0:
        return  # too close to flipping: nothing certified
    assert (state[0, 0, 1] == 2) == _reference(pos, scene)
    m = math.sqrt(margin2[0, 0, 1])
    moved = pos + np.array([[u1 * m * math.cos(a1), u1 * m * math.sin(a1)],
                            [u2 * m * math.cos(a2), u2 * m * math.sin(a2)]])
    if np.linalg.norm(moved[1] - moved[0]) > WREACH:
        return  # beyond the reach the near lists were built for
    want = _reference(moved, scene)
    assert (state[0, 0, 1] == 2) == want  # the certificate's claim, against the reference
    assert _test(moved, scene, cache, cap) == want  # and through the certified path


def _pair(sc, seeds, steps, poke=None):
    """Positions of the same run with and without certificates, every 25 steps."""
    rules = params.load("lj")
    out = []
    for on in (True, False):
        e = BatchEngine(sc, seeds, rules)
        if not on:
            e.disable_sight_certificates()
        trace = []
        for t in range(steps):
            if poke is not None:
                poke(e, t)
            e.step()
            if t % 25 == 0:
                trace.append(e.pos.copy())
        assert e._sight[0].shape[1] == (sc.robots_count if on else 1)
        out.append(np.stack(trace))
    return out


def test_certificates_change_nothing_in_the_rooms_world():
    sc = scenario.load("rooms", world_steps=400, robots_count=30)
    with_, without = _pair(sc, [3, 4], 400)
    assert np.array_equal(with_, without)


def test_certificates_change_nothing_with_sensor_noise():
    sc = scenario.load("rooms", world_steps=300, robots_count=24, noise_sensor=0.1)
    with_, without = _pair(sc, [5], 300)
    assert np.array_equal(with_, without)


def test_positions_set_from_outside_count_as_moves():
    """A robot carried off by hand, and an environment reset mid-run."""
    def poke(e, t):
        if t == 120:
            e.pos[0, 3] = e.pos[0, 3] + np.array([37.0, -11.0])
        if t == 200:
            e.reset(1)

    sc = scenario.load("rooms", world_steps=300, robots_count=24)
    with_, without = _pair(sc, [6, 7], 300, poke)
    assert np.array_equal(with_, without)


def test_the_worlds_visibility_with_certificates_is_the_same():
    """``BatchEngine.visibility`` (the world's perception and radio) at every tick of a
    rooms run, at two ranges through one set of certificates, against a fresh test."""
    sc = scenario.load("rooms", world_steps=200, robots_count=30)
    rules = params.load("lj")
    e, plain = BatchEngine(sc, [8], rules), BatchEngine(sc, [8], rules)
    plain.disable_sight_certificates()
    for _ in range(200):
        for rng in (sc.sensor_range, 2 * sc.sensor_range):
            plain.pos = e.pos
            assert np.array_equal(e.visibility(0, rng), plain.visibility(0, rng))
        e.step()
    assert (e.visibility_sight()[0] > 0).any()  # certificates were made and kept
