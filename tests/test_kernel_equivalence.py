"""Two paths, one answer: the compiled kernel equals the reference mind step bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from agents import params
from world import medium, scenario
from world.engine import BatchEngine

CASES = [
    ("field", {}),
    ("field", {"controller_law": "newtonian"}),
    ("field", {"robots_formation": "square", "noise_sensor": 0.05, "noise_actuation": 0.05,
               "obstacles_safety_zone": True}),
    ("field", {"world_dimension": 3, "robots_count": 24}),
    ("field", {"robots_count": 90, "obstacles_occlusion": True}),  # cell-list path
    ("corridor", {"robots_count": 30, "world_steps": 40}),
]


@pytest.mark.parametrize("name,over", CASES,
                         ids=[f"{n}-{'-'.join(o) or 'default'}" for n, o in CASES])
def test_kernel_equals_reference(name, over):
    sc = scenario.load(name, **over)
    rules = params.load(sc.controller_law)
    fast = BatchEngine(sc, [3, 11], rules)
    ref = BatchEngine(sc, [3, 11], rules, mode="reference")
    for _ in range(45):
        a, b = fast.step(), ref.step()
        assert np.array_equal(fast.pos, ref.pos)
        assert np.array_equal(fast.vel, ref.vel)
        for field in ("lcc", "at_goal", "inside", "hit", "dist_nbrs", "active", "stage"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), field


@pytest.mark.parametrize("occlusion", [False, True])
def test_kernel_visible_sets_equal_the_medium(occlusion):
    sc = scenario.load("corridor", robots_count=80, obstacles_occlusion=occlusion)
    eng = BatchEngine(sc, [5], params.load("lj"), visible_k=79)
    for _ in range(30):
        pos = eng.pos.copy()
        eng.step()
        want = medium.robot_visibility(pos, sc.sensor_range, eng.obstacles, eng.radii, occlusion)[0]
        got = np.zeros_like(want)
        for i in range(eng.N):
            got[i, eng.vis_ids[0, i, : eng.vis_count[0, i]]] = True
        assert np.array_equal(got, want)


@pytest.mark.parametrize("law", ["lj", "newtonian"])
def test_kernel_equals_reference_with_one_genome_per_robot(law):
    """Heterogeneous swarms (and one homogeneous env beside them) take the uncached pair
    path; the homogeneous one takes the pair cache. Both equal the reference."""
    sc = scenario.load("field", controller_law=law, obstacles_occlusion=True)
    base = params.load(law)
    rules = np.broadcast_to(base, (2, sc.robots_count, base.size)).copy()
    rules[1, :, 0] *= 1.0 + 1e-3 * np.arange(sc.robots_count)  # env 1: one law per robot
    fast = BatchEngine(sc, [3, 11], rules)
    ref = BatchEngine(sc, [3, 11], rules, mode="reference")
    for _ in range(45):
        a, b = fast.step(), ref.step()
        assert np.array_equal(fast.pos, ref.pos) and np.array_equal(fast.vel, ref.vel)
        assert np.array_equal(a.lcc, b.lcc) and np.array_equal(a.dist_nbrs, b.dist_nbrs)
