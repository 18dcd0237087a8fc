"""One environment over threads: the wide step equals the fused step bit for bit."""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np
import pytest

from agents import params
from world import scenario
from world.engine import BatchEngine
from world.kernel import laws as kernel_laws
from world.kernel import wide as kernel_wide
from world.kernel.factory import wide_step_for

OUTPUTS = ("lcc", "at_goal", "inside", "hit", "dist_nbrs", "active", "stage")
CASES = [
    ("field", {"robots_count": 300, "obstacles_count": 60}),
    ("field", {"robots_count": 200, "controller_law": "newtonian", "noise_sensor": 0.05,
               "noise_actuation": 0.05, "robots_formation": "square",
               "obstacles_safety_zone": True}),
    ("field", {"robots_count": 150, "world_dimension": 3}),
    ("rooms", {"robots_count": 120}),  # walls and occlusion: lines of sight tested directly
    ("corridor", {"robots_count": 100, "world_steps": 30}),
]


def _lockstep(sc, rules, steps, threads, seeds=(5,)):
    """An engine forced onto the wide step beside one on the fused step, compared after
    every step; the fused step on one thread, the wide one on ``threads``."""
    fused = BatchEngine(sc, list(seeds), rules, visible_k=8, kernel_step="fused")
    wide = BatchEngine(sc, list(seeds), rules, visible_k=8, kernel_step="wide")
    before = numba.get_num_threads()
    try:
        for _ in range(steps):
            numba.set_num_threads(1)
            a = fused.step()
            numba.set_num_threads(threads)
            b = wide.step()
            assert np.array_equal(fused.pos, wide.pos)
            assert np.array_equal(fused.vel, wide.vel)
            for field in OUTPUTS:
                assert np.array_equal(getattr(a, field), getattr(b, field)), field
            assert np.array_equal(fused.vis_count, wide.vis_count)
            k = np.minimum(fused.vis_count, fused.visible_k)
            for e, i in np.ndindex(k.shape):
                assert np.array_equal(fused.vis_ids[e, i, :k[e, i]], wide.vis_ids[e, i, :k[e, i]])
    finally:
        numba.set_num_threads(before)
    return fused


@pytest.mark.parametrize("name,over", CASES,
                         ids=[f"{n}-{'-'.join(o)}" for n, o in CASES])
def test_the_wide_step_equals_the_fused_step(name, over):
    sc = scenario.load(name, **over)
    moved = _lockstep(sc, params.load(sc.controller_law), 25, threads=2)
    assert moved.tick == 25


def test_the_wide_step_equals_the_fused_step_with_one_genome_per_robot():
    sc = scenario.load("field", robots_count=160, controller_law="lj")
    base = params.load("lj")
    rules = np.broadcast_to(base, (1, sc.robots_count, base.size)).copy()
    rules[0, :, 0] *= 1.0 + 1e-3 * np.arange(sc.robots_count)
    _lockstep(sc, rules, 20, threads=2)


def test_a_crowd_with_more_links_than_kept_is_joined_in_full():
    """Robots packed far closer than R: each has more later links than a robot keeps
    (``LINKS_KEPT``), so the serial join finds them again; the components still agree."""
    sc = scenario.load("field", robots_count=120, robots_start_radius=0.5, obstacles_count=0)
    start = BatchEngine(sc, [5], params.load("lj")).pos[0]
    near = np.linalg.norm(start[:, None] - start[None], axis=-1) <= 1.5 * sc.R
    later_links = np.triu(near, 1).sum(axis=1)
    assert later_links.max() > kernel_laws.LINKS_KEPT
    _lockstep(sc, params.load("lj"), 3, threads=2)


def test_an_unknown_kernel_step_is_refused():
    with pytest.raises(ValueError, match="kernel_step must be one of auto, fused, wide"):
        BatchEngine(scenario.load("field"), [1], params.load("lj"), kernel_step="fast")


def test_a_users_law_has_its_own_wide_step(monkeypatch):
    """The spring of examples/custom_law.py with its compiled twin: the wide step built
    for it (world.kernel.factory) equals its fused step."""
    from dataclasses import replace

    from agents.law_registry import register_law

    monkeypatch.syspath_prepend(str(Path(__file__).parent.parent / "examples"))
    from custom_law import SPRING, spring_kernel

    law = register_law(replace(SPRING, kernel=spring_kernel))
    try:
        step = wide_step_for(law)
        assert step is not kernel_wide.wide_step
        sc = scenario.load("field", controller_law="spring", robots_count=80,
                           obstacles_count=10, world_steps=12)
        fused = BatchEngine(sc, [2], law.default_rules, kernel_step="fused")
        wide = BatchEngine(sc, [2], law.default_rules, kernel_step="wide")
        assert wide._step_kernel()[0] is step
        start = fused.pos.copy()
        for _ in range(10):
            a, b = fused.step(), wide.step()
            assert np.array_equal(fused.pos, wide.pos)
            assert np.array_equal(a.lcc, b.lcc)
        assert np.linalg.norm(fused.pos - start, axis=-1).min() > 0
    finally:
        register_law(replace(SPRING, kernel=None))
