"""Eq 4.2 on the five-stage corridor: the whole task scored, and the robots off the task
skipped by the kernel without changing a number."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents import params
from observer.fitness import Weights, evaluate, penalties, reached
from world import scenario
from world.engine import BatchEngine

SMALL = {"robots_count": 12, "obstacles_count": 30, "world_steps": 70, "world_stages": 3}


@pytest.mark.parametrize("occlusion", [False, True])
def test_penalty_equals_the_reference_run_of_every_robot(occlusion):
    """The kernel skips the forces of robots left behind; the reference mind step
    computes every robot's: the penalties, stage closes and survivors are equal."""
    sc = scenario.load("corridor", obstacles_occlusion=occlusion, **SMALL)
    rules = params.load("lj", "lj-large-clear")
    fast = BatchEngine(sc, [3, 8, 21], rules)
    full = BatchEngine(sc, [3, 8, 21], rules, mode="reference")
    a, b = penalties(fast), penalties(full)
    assert np.array_equal(a, b)
    assert np.array_equal(fast.pos, full.pos) and np.array_equal(fast.active, full.active)
    assert np.array_equal(reached(fast), reached(full))
    assert (~fast.active).any(), "the case must leave robots behind to test the skip"


def test_corridor_counts_the_last_goals_survivors_against_the_initial_swarm():
    sc = scenario.load("corridor", obstacles_occlusion=False, **SMALL)
    rules = params.load("lj", "lj-large-clear")
    eng = BatchEngine(sc, [3, 8, 21], rules)
    closes = []
    collide = np.zeros(eng.B)
    while not eng.done.all():
        on = eng.active & ~eng.done[:, None]
        res = eng.step()
        collide += (res.inside & on).sum(axis=1)
        closes += res.closed
    last = {e: surv for e, stage, surv, _ in closes if stage == sc.world_stages - 1}
    want = np.array([last.get(e, 0) for e in range(eng.B)])
    assert np.array_equal(reached(eng), want)
    # the not-reached term is against 80% of the 12 robots released, whatever the stages
    w = Weights(collision=0.0, cohesion=0.0, notreach=1.0)
    got = penalties(BatchEngine(sc, [3, 8, 21], rules), w)
    quota = math.ceil(0.8 * sc.robots_count)
    assert np.array_equal(got, np.maximum(quota - want, 0).astype(float))


def test_field_penalty_is_the_chapter_4_formula():
    """On the field every robot is on the task at every step: the same terms as ever."""
    sc = scenario.load("field", robots_count=10, obstacles_count=12, world_steps=80)
    g = params.load("lj", "lj-handset")
    eng = BatchEngine(sc, [4, 9], g)
    collide, cohesion = np.zeros(2), np.zeros(2)
    while not eng.done.all():
        live = ~eng.done
        res = eng.step()
        collide += np.where(live, res.inside.sum(axis=1), 0)
        cohesion += np.where(live, np.abs(res.dist_nbrs - 6).sum(axis=1), 0)
    missing = np.maximum(8 - eng.at_goal.sum(axis=1), 0) * 80
    want = (10000.0 * collide + cohesion + 10.0 * missing) / 80
    assert np.array_equal(evaluate(sc, g, [4, 9])[0], want)


def test_evolve_on_the_corridor_records_the_probe_of_its_best_set(tmp_path):
    """``daedalus evolve --scenario corridor --scenario-set obstacles_occlusion=false``:
    the run's provenance names the corridor without occlusion, and the history holds the
    best set's share at the last goal on held-out corridors."""
    import json

    from daedalus.cli.main import main

    out = tmp_path / "run"
    assert main(["evolve", "--scenario", "corridor", "--scenario-set",
                 "obstacles_occlusion=false", "--robots", "6", "--obstacles", "10",
                 "--steps", "40", "--population", "4", "--generations", "2", "--envs", "2",
                 "--workers", "1", "--no-plots", "--out", str(out)]) == 0
    best = json.loads((out / "best.json").read_text())["provenance"]
    assert best["scenario"] == "corridor" and best["world"]["occlusion"] is False
    assert best["world"]["kind"] == "corridor"
    assert set(best["best_reached"]) == {"1", "2"}  # the first and the last generation
    assert all(0.0 <= v <= 1.0 for v in best["best_reached"].values())
