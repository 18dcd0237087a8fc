"""The numpy medium a world ticks on while its kernels compile equals the compiled one.

A world on a cold numba cache starts at once on ``world.medium``'s visibility and
``world.metrics_core``'s connectivity, and takes the compiled ones between two ticks
once they are cached: the run must not depend on when that happens.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents import params
from world import scenario
from world.engine import BatchEngine


def _engines(name: str, seed: int = 5):
    sc = scenario.load(name)
    rules = params.load(sc.controller_law, sc.controller_rules)
    compiled = BatchEngine(sc, [seed], rules, mode="reference")
    numpy_ = BatchEngine(sc, [seed], rules, mode="reference")
    numpy_.compiled_medium = False
    return sc, compiled, numpy_


@pytest.mark.parametrize("name", ["corridor", "rooms", "field"])
def test_the_numpy_medium_gives_the_compiled_visibility_and_run(name):
    sc, compiled, numpy_ = _engines(name)
    assert numpy_.numpy_medium_fits()
    for _ in range(60):
        for rng in {sc.sensor_range, sc.radio_range}:
            np.testing.assert_array_equal(numpy_.visibility(0, rng), compiled.visibility(0, rng))
        a, b = compiled.step(), numpy_.step()
        np.testing.assert_array_equal(b.lcc, a.lcc)
        np.testing.assert_array_equal(b.dist_nbrs, a.dist_nbrs)
        np.testing.assert_array_equal(numpy_.pos, compiled.pos)
    assert compiled.vel.any()  # the swarm moved: the comparison had something to compare


def test_switching_to_the_compiled_medium_mid_run_changes_nothing():
    _, compiled, switched = _engines("corridor")
    for t in range(80):
        switched.compiled_medium = t >= 30
        compiled.step(), switched.step()
    np.testing.assert_array_equal(switched.pos, compiled.pos)
    np.testing.assert_array_equal(switched.vel, compiled.vel)


def test_a_swarm_too_large_for_the_numpy_medium_waits_for_the_kernels():
    sc = scenario.load("swarm")
    eng = BatchEngine(sc, [1], params.load(sc.controller_law, sc.controller_rules),
                      mode="reference")
    assert not eng.numpy_medium_fits()
