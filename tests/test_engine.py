"""Batch engine: determinism, layout independence, the corridor rules, reaching the goal."""

from __future__ import annotations

import numpy as np

from agents import params
from observer.batch import run_envs
from world import scenario
from world.engine import BatchEngine


def run(sc, seeds, steps, rules):
    eng = BatchEngine(sc, seeds, rules)
    for _ in range(steps):
        eng.step()
    return eng


def test_same_seed_twice_gives_identical_arrays(field, lj_rules):
    a = run(field, [4, 5], 150, lj_rules)
    b = run(field, [4, 5], 150, lj_rules)
    assert np.array_equal(a.pos, b.pos) and np.array_equal(a.vel, b.vel)
    assert np.array_equal(a.damaged, b.damaged)


def test_different_seeds_give_different_worlds(field, lj_rules):
    a = run(field, [4], 1, lj_rules)
    b = run(field, [5], 1, lj_rules)
    assert not np.array_equal(a.obstacles, b.obstacles)


def test_an_environment_alone_equals_it_inside_a_batch_of_8(field, lj_rules):
    seeds = [21, 22, 23, 24, 25, 26, 27, 28]
    batch = run(field, seeds, 200, lj_rules)
    for k in (0, 5):
        alone = run(field, [seeds[k]], 200, lj_rules)
        assert np.array_equal(alone.pos[0], batch.pos[k])
        assert np.array_equal(alone.vel[0], batch.vel[k])


def test_inactive_robots_stop():
    sc = scenario.load("field", robots_count=10, obstacles_count=0)
    eng = BatchEngine(sc, [1], params.load("lj"))
    eng.active[0, :3] = False
    eng.step()
    eng.step()
    assert np.all(eng.vel[0, :3] == 0.0)
    assert np.any(eng.vel[0, 3:] != 0.0)


def test_corridor_stage_rules():
    sc = scenario.load("corridor", robots_count=12, obstacles_count=0, world_steps=600)
    eng = BatchEngine(sc, [2], params.load("lj"))
    eng.damaged[0, :] = True
    closed = []
    while not eng.done[0] and len(closed) < 1:
        closed += eng.step().closed
    env, stage, survivors, damaged = closed[0]
    assert (env, stage) == (0, 0)
    arrived = eng.active[0]
    assert survivors == arrived.sum() and damaged == survivors
    assert np.all(eng.stage[0][arrived] == 1), "survivors go on to the next goal"
    assert not eng.damaged[0][arrived].any(), "survivors are repaired"
    assert np.all(eng.vel[0][~arrived] == 0.0), "left-behind robots stop"


def test_forty_robots_reach_the_goal_with_the_shipped_lj_rules(lj_rules):
    sc = scenario.load("field", robots_count=40, obstacles_count=90)
    runs = run_envs(sc, lj_rules, [101, 102, 103, 104, 105, 106])
    reach = np.array([r.reachability for r in runs])
    ttg = [r.time_to_goal for r in runs]
    assert reach.mean() >= 80.0, reach
    assert sum(t is not None for t in ttg) >= 4, ttg
    lcc = np.array([r.connectivity for r in runs])
    assert lcc.mean() >= 20, "the swarm stays a connected lattice for most of the run"
