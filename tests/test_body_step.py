"""A world's body step compiled (``world.kernel.bodies``) equals the numpy reference
(``world.body``) bit for bit: commands and coasting, noise, the speed limit, walls,
collisions and the goal, in 2-D and 3-D, with drawn walls and with occlusion."""

from __future__ import annotations

import numpy as np
import pytest

from agents import params
from world import scenario
from world.engine import BatchEngine

CASES = [
    ("corridor", {"robots_count": 40}),
    ("corridor", {"robots_count": 30, "noise_actuation": 0.1, "obstacles_occlusion": True}),
    ("rooms", {"robots_count": 30}),
    ("cul-de-sac", {"robots_count": 20, "noise_actuation": 0.05}),
    ("field", {"world_dimension": 3, "robots_count": 60}),
]


def _engines(name, over):
    sc = scenario.load(name, **over)
    rules = params.load(sc.controller_law, sc.controller_rules)
    fast = BatchEngine(sc, [7], rules, mode="reference")
    ref = BatchEngine(sc, [7], rules, mode="reference")
    fast.compiled_medium, ref.compiled_medium = True, False
    return sc, fast, ref


def _commands(rng, eng, sc):
    """Towards the goal at up to 1.5 vmax (into the obstacles on the way), with a kick."""
    to_goal = eng.goal_of_robots() - eng.pos
    dist = np.linalg.norm(to_goal, axis=-1, keepdims=True)
    speed = sc.robots_vmax * rng.uniform(0.2, 1.5, dist.shape)
    kick = rng.normal(0.0, 0.3 * sc.robots_vmax, to_goal.shape)
    return to_goal / np.maximum(dist, 1e-9) * speed + kick


@pytest.mark.parametrize("name,over", CASES,
                         ids=[f"{n}-{'-'.join(o)}" for n, o in CASES])
def test_compiled_body_step_equals_the_numpy_reference(name, over):
    sc, fast, ref = _engines(name, over)
    rng = np.random.default_rng(3)
    hits = arrived = 0
    for _ in range(120):
        cmd = _commands(rng, fast, sc)
        has = rng.random((1, fast.N)) < 0.85  # the rest coast
        a, b = fast.apply(cmd, has), ref.apply(cmd, has)
        assert np.array_equal(fast.pos, ref.pos)
        assert np.array_equal(fast.vel, ref.vel)
        for field in ("inside", "hit", "at_goal", "dist_nbrs", "lcc", "stage", "active"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), field
        hits += int(a.hit.sum())
        arrived += int(a.at_goal.sum())
    assert hits > 0  # the case reaches what it tests: collisions happened
    if name == "corridor":
        assert arrived > 0  # and arrivals


def test_external_poses_take_the_numpy_path_and_still_agree():
    """A hardware body's pose replaces the integration: it can jump past the compiled
    step's obstacle lists, so that step is not taken; both engines agree."""
    sc, fast, ref = _engines("corridor", {"robots_count": 20})
    rng = np.random.default_rng(5)
    ext = np.zeros((1, fast.N), bool)
    ext[0, 3] = True
    for _ in range(30):
        cmd = _commands(rng, fast, sc)
        has = np.ones((1, fast.N), bool)
        pose = fast.pos + rng.normal(0.0, 20.0, fast.pos.shape)
        vel = rng.normal(0.0, 1.0, fast.pos.shape)
        fast.apply(cmd, has, ext, pose, vel)
        ref.apply(cmd, has, ext, pose, vel)
        assert np.array_equal(fast.pos, ref.pos)
        assert np.array_equal(fast.inside, ref.inside)
