"""kernel_step="auto": one thread or every thread, whichever the engine's own steps
measure faster (world.kernel.choice), with the same results bit for bit."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from agents import params
from world import scenario
from world.engine import WIDE_MIN_ROBOTS, BatchEngine
from world.kernel import choice as kc
from world.kernel import wide as kernel_wide


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def drive(chooser: kc.StepChooser, cost: dict, steps: int, clock: Clock | None = None):
    """``steps`` steps where candidate c takes ``cost[c]`` seconds; the picks made."""
    picks = []
    for _ in range(steps):
        c = chooser.pick()
        picks.append(c)
        if clock is not None:
            clock.t += cost[c]
        chooser.record(cost[c])
    return picks


def test_threads_that_lose_are_dropped_and_threads_that_win_are_kept():
    slow = kc.StepChooser(clock=Clock())
    drive(slow, {0: 0.002, 1: 0.003}, 200)
    assert slow.kept == 0 and slow.state()["kept"] == "one thread"
    fast = kc.StepChooser(clock=Clock())
    drive(fast, {0: 0.003, 1: 0.002}, 200)
    assert fast.kept == 1 and fast.state() == {"kept": "every thread", "trials": 1,
                                               "switches": 1, "measuring": False}


def test_a_second_core_must_earn_its_place():
    near = kc.StepChooser(clock=Clock())
    drive(near, {0: 0.0030, 1: 0.0029}, 200)  # 3% faster: within the margin
    assert near.kept == 0


def test_the_first_step_of_each_is_not_timed():
    ch = kc.StepChooser(clock=Clock())
    assert ch.pick() == 0
    ch.record(5.0)  # a compile: not counted
    picks = drive(ch, {0: 0.003, 1: 0.002}, 4)  # one block of one thread
    assert picks == [0, 0, 0, 0] and ch._sums[0] == [pytest.approx(0.012), 4]
    assert ch.pick() == 1
    ch.record(5.0)  # every thread's first step: a compile too
    drive(ch, {0: 0.003, 1: 0.002}, 100)
    assert ch.kept == 1 and ch._mean == pytest.approx(0.002)


def test_a_clear_loss_ends_the_trial_after_one_round():
    ch = kc.StepChooser(clock=Clock())
    picks = drive(ch, {0: 0.001, 1: 0.010}, 60)
    # warm-ups, one block of ten one-thread steps, one of one stalled step: then one thread
    assert picks[0] == 0 and picks[11:13] == [1, 1] and picks.count(1) == 2
    assert ch.kept == 0
    assert not ch._in_trial


def test_rechecks_come_later_while_the_choice_holds_and_at_once_on_drift():
    clock = Clock()
    ch = kc.StepChooser(clock=clock)
    drive(ch, {0: 0.001, 1: 0.002}, 5000, clock)
    # 5 s of steps: trials at 0 and at 2 s, the next 4 s after that
    assert ch.trials == 2 and ch._interval == 2 * kc.RECHECK_S
    drive(ch, {0: 0.001, 1: 0.002}, 10000, clock)  # 10 s more: at about 6 s and 14 s
    assert ch.trials == 4 and ch._interval == 8 * kc.RECHECK_S
    before = ch.trials
    drive(ch, {0: 0.004, 1: 0.002}, 200, clock)  # load lands on the one thread
    assert ch.trials == before + 1 and ch.kept == 1 and ch.switches == 1
    assert ch._interval == kc.RECHECK_S  # a switch starts the schedule again


@pytest.fixture
def two_threads():
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs two numba threads")
    before = numba.get_num_threads()
    numba.set_num_threads(2)
    yield
    numba.set_num_threads(before)


def test_auto_chooses_only_where_threads_can_share_the_work(two_threads):
    sc = scenario.load("field", robots_count=WIDE_MIN_ROBOTS, obstacles_count=10)
    rules = params.load("lj")
    one = BatchEngine(sc, [1], rules)
    assert one._step_kernel() == (one._fused_step, 1)  # a trial starts on one thread
    assert one._step_kernel()[0] is kernel_wide.wide_step or one._chooser._turn == 0
    many = BatchEngine(sc, [1, 2], rules)
    assert many._step_kernel() == (many._fused_step, 1) and many.kernel_choice() is not None
    small = BatchEngine(scenario.load("field", robots_count=WIDE_MIN_ROBOTS - 1), [1], rules)
    # one environment the wide step does not take: one thread's work, on one thread
    assert small._step_kernel() == (small._fused_step, 1) and small.kernel_choice() is None
    seen = BatchEngine(sc.with_overrides(obstacles_occlusion=True), [1], rules)
    assert seen._step_kernel() == (seen._fused_step, 1)  # lines of sight keep their cache
    forced = BatchEngine(sc, [1], rules, kernel_step="fused")
    assert forced._step_kernel() == (forced._fused_step, 2)
    wide = BatchEngine(sc, [1, 2], rules, kernel_step="wide")
    assert wide._step_kernel() == (kernel_wide.wide_step, 2)
    numba.set_num_threads(1)
    assert one._step_kernel() == (one._fused_step, 1) and one.kernel_choice() is None


@pytest.mark.parametrize("robots,envs", [(WIDE_MIN_ROBOTS, 1), (40, 3)])
def test_auto_ends_where_the_fused_step_ends_whatever_it_takes(two_threads, robots, envs,
                                                                monkeypatch):
    """With a trial every few steps (blocks of one step), auto switches between one
    thread and every thread all the time; the positions stay those of the fused step."""
    monkeypatch.setattr(kc, "BLOCK_S", 0.0)
    monkeypatch.setattr(kc, "RECHECK_S", 0.0)
    monkeypatch.setattr(kc, "WINDOW_S", 0.0)
    sc = scenario.load("field", robots_count=robots, obstacles_count=30, world_steps=400)
    rules = params.load("lj")
    auto = BatchEngine(sc, list(range(1, envs + 1)), rules)
    fused = BatchEngine(sc, list(range(1, envs + 1)), rules, kernel_step="fused")
    picks = []
    for _ in range(40):
        auto.step()
        picks.append(auto._chooser._picked)
        numba.set_num_threads(1)
        fused.step()
        numba.set_num_threads(2)
        assert numba.get_num_threads() == 2  # auto gives the caller's threads back
    assert set(picks) == {0, 1} and auto.kernel_choice()["trials"] > 3
    assert np.array_equal(auto.pos, fused.pos) and np.array_equal(auto.vel, fused.vel)
