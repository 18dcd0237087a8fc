"""Who goes on at a corridor stage's close: the robots that reached the goal at any tick of
the stage (thesis §6.4.1, §7.4: the others are "left behind"); a field keeps Chapter 5's
"within the goal radius at the end of the permitted time"."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from agents import params
from world import scenario, stages
from world.engine import BatchEngine


def _engine(kind: str, at_goal, ever, stage_tick: int, steps: int = 100):
    n = len(at_goal)
    sc = SimpleNamespace(world_kind=kind, world_stages=5, world_steps=steps)
    return SimpleNamespace(
        sc=sc, active=np.ones((1, n), bool), at_goal=np.array([at_goal], bool),
        ever_at_goal=np.array([ever], bool), damaged=np.zeros((1, n), bool),
        vel=np.ones((1, n, 2)), stage=np.zeros((1, n), np.int64),
        stage_tick=np.array([stage_tick]), done=np.zeros(1, bool))


def test_a_robot_pushed_out_of_the_goal_still_goes_on():
    # robot 0 reached the goal and was pushed out; robot 1 never reached it; robot 2 is in
    eng = _engine("corridor", [False, False, True], [True, False, True], stage_tick=100)
    closed = stages.apply(eng)
    assert closed == [(0, 0, 2, 0)]
    assert eng.active[0].tolist() == [True, False, True]
    assert eng.stage[0].tolist() == [1, 0, 1]
    assert np.all(eng.vel[0, 1] == 0.0) and np.all(eng.vel[0, 0] == 1.0)


def test_the_stage_closes_early_once_every_active_robot_has_reached_it():
    eng = _engine("corridor", [False, True], [True, True], stage_tick=10)
    assert stages.apply(eng) == [(0, 0, 2, 0)]
    not_yet = _engine("corridor", [False, True], [False, True], stage_tick=10)
    assert stages.apply(not_yet) == []


def test_a_field_counts_only_the_robots_inside_at_the_end():
    eng = _engine("field", [False, True], [True, True], stage_tick=100)
    assert stages.apply(eng) == [(0, 0, 1, 0)]
    assert eng.done[0]


def test_engine_survivors_are_the_robots_that_reached_the_goal():
    """A whole corridor stage on the engine: every robot the stage passes on was within the
    goal radius at some tick, and every robot that was goes on (crowding at the goal
    cannot leave an arrival behind)."""
    sc = scenario.load("corridor", robots_count=30, obstacles_count=0, world_steps=900)
    eng = BatchEngine(sc, [3], params.load("lj"))
    ever = np.zeros(30, bool)
    while not eng.done[0]:
        res = eng.step()
        ever |= res.at_goal[0]
        if res.closed:
            break
    went_on = eng.active[0]
    assert went_on.any()
    assert np.array_equal(went_on, ever)
