"""Issue 13's learner settings: patience, mutation reading, mutation of received rules,
the left-behind penalty. Each is validated, serialisable, deterministic, changes the
behaviour in the expected direction on a tiny case, and is off by default."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from agents import params, radio, rng
from agents.genome import LENNARD_JONES, LJ_SPEC
from agents.learner import LearnerConfig, init_learner, initial_rules, learn, mutate_block
from agents.mind import MindConfig, initial_state
from agents.perception import Perception
from daedalus.cli.errors import UserError

BASE = params.load("lj")
RANGE = LJ_SPEC.high - LJ_SPEC.low
MID = (LJ_SPEC.low + LJ_SPEC.high) / 2


def _p(pos, goal, vel, active=None):
    n, d = pos.shape
    return Perception(
        velocity=vel, goal=goal - pos, robot_rel=np.zeros((n, 0, d)),
        robot_id=np.zeros((n, 0), np.int64), robot_spin=np.zeros((n, 0), np.int8),
        obstacle_rel=np.zeros((n, 0, d)), obstacle_radius=np.zeros((n, 0)),
        hit=np.zeros(n, bool), damaged=np.zeros(n, bool), at_goal=np.zeros(n, bool),
        stage=np.zeros(n, np.int64), active=np.ones(n, bool) if active is None else active)


def _state(n, lc, rate=0.05, rules=None):
    cfg = MindConfig(law=LENNARD_JONES, learner=lc)
    rules = np.tile(BASE, (n, 1)) if rules is None else rules
    return cfg, init_learner(initial_state(np.arange(n), 7, rules, mutation_rate=rate), cfg)


# ------------------------------------------------------------------ config
NEW = dict(patience=10, mutation="per-allele", allele_sigma=0.2, mutate_received=True,
           left_behind_cost=3.0)


def test_defaults_are_the_chosen_readings():
    """The readings chosen by the rule of docs/physics.md; the silent parameters'
    defaults are what the sweep rule gave on the sweeps in docs/artifacts/readings.json."""
    import json
    from pathlib import Path

    c = LearnerConfig()
    assert (c.mutation, c.mutate_received, c.left_behind_cost) == ("per-allele", False, 1.0)
    doc = json.loads((Path(__file__).resolve().parents[1] / "docs" / "artifacts"
                      / "readings.json").read_text())
    sweeps = doc["raw"]["sweeps"]
    assert sweeps["patience"]["default"] == c.patience
    assert sweeps["mutation sigma"]["default"] == c.allele_sigma


def test_settings_round_trip_and_are_validated():
    c = LearnerConfig(survival="receive", **NEW)
    assert LearnerConfig.from_dict(c.to_dict()) == c
    bad = [({"mutation": "gaussian"}, "mutation must be"),
           ({"allele_sigma": 0.0}, "allele_sigma"), ({"allele_sigma": 1.5}, "allele_sigma"),
           ({"mutate_received": 1}, "mutate_received"),
           ({"left_behind_cost": -1.0}, "left_behind_cost"),
           ({"left_behind_cost": float("inf")}, "left_behind_cost"),
           ({"patience": 0}, "patience"), ({"patience": 2.5}, "patience must be an integer")]
    for over, msg in bad:
        with pytest.raises(ValueError, match=msg):
            LearnerConfig.from_dict({**c.to_dict(), **over})


# ------------------------------------------------------------------ mutation reading
def test_range_reading_is_todays_formula():
    rules = np.tile(BASE, (6, 1))
    ids = np.arange(6)
    got = mutate_block(rules, LENNARD_JONES, "gr", 0.05, 3, ids, 9)
    z = rng.normal(3, ids, 9, rng.PURPOSE["mutation"], 13, extra=3)
    cols = LJ_SPEC.indices("gr")
    want = rules.copy()
    want[:, cols] = np.clip(rules[:, cols] + (z * (0.05 * RANGE))[:, cols], LJ_SPEC.low[cols],
                            LJ_SPEC.high[cols])
    assert np.array_equal(got, want)
    assert np.array_equal(got, mutate_block(rules, LENNARD_JONES, "gr", 0.05, 3, ids, 9, 0,
                                            "range", 0.7))  # sigma unused by "range"


def test_per_allele_reading_is_pm_per_allele_with_a_fixed_sigma():
    n = 4000
    rules = np.tile(MID, (n, 1))  # mid-range: no clipping at the bounds
    ids = np.arange(n)
    cols = LJ_SPEC.indices("rr")
    other = np.setdiff1d(np.arange(13), cols)
    for rate in (0.05, 0.3):
        out = mutate_block(rules, LENNARD_JONES, "rr", rate, 5, ids, 2, 0, "per-allele", 0.1)
        moved = out != rules
        assert not moved[:, other].any()  # only the block
        share = moved[:, cols].mean()
        assert abs(share - rate) < 4 * np.sqrt(rate * (1 - rate) / moved[:, cols].size)
        z = ((out - rules) / (0.1 * RANGE))[:, cols][moved[:, cols]]
        assert 0.9 < z.std() < 1.1 and abs(z.mean()) < 0.1  # N(0, 0.1 x range), any rate
    none = mutate_block(rules, LENNARD_JONES, "rr", 0.0, 5, ids, 2, 0, "per-allele")
    assert np.array_equal(none, rules)
    again = mutate_block(rules, LENNARD_JONES, "rr", 0.3, 5, ids, 2, 0, "per-allele", 0.1)
    assert np.array_equal(again, mutate_block(rules, LENNARD_JONES, "rr", 0.3, 5, ids, 2, 0,
                                              "per-allele", 0.1))
    with pytest.raises(ValueError, match="reading"):
        mutate_block(rules, LENNARD_JONES, "rr", 0.3, 5, ids, 2, 0, "both")


def test_initial_rules_per_allele():
    a = initial_rules(MID, LENNARD_JONES, 5, 400, 0.01)
    assert np.array_equal(a, initial_rules(MID, LENNARD_JONES, 5, 400, 0.01, "range", 0.3))
    b = initial_rules(MID, LENNARD_JONES, 5, 400, 0.01, "per-allele")
    assert (a != MID).mean() > 0.99  # range: every allele moves a little
    assert 0.005 < (b != MID).mean() < 0.015  # per-allele: about 1% of them, by more
    assert np.abs(b - MID).max() > np.abs(a - MID).max()
    assert np.array_equal(b, initial_rules(MID, LENNARD_JONES, 5, 400, 0.01, "per-allele"))


def test_online_start_uses_the_reading():
    from world import scenario
    from world.online import OnlineSetup, start_rules

    sc = scenario.load("corridor", robots_count=20)
    r0, _ = start_rules(sc, OnlineSetup(BASE, LearnerConfig(survival="receive",
                                                            mutation="range")), 3)
    r1, _ = start_rules(sc, OnlineSetup(BASE, LearnerConfig(survival="receive")), 3)
    assert np.array_equal(r0, initial_rules(BASE, LENNARD_JONES, 3, 20, 0.01))
    assert (r1 != BASE).mean() < (r0 != BASE).mean()


# ------------------------------------------------------------------ patience
def _first_panic(lc, ticks=120):
    """A lone robot that does not move: the tick its rules first change."""
    cfg, st = _state(1, lc)
    inbox = radio.empty_inbox(13)
    p = _p(np.zeros((1, 2)), np.array([[500.0, 0.0]]), np.zeros((1, 2)))
    for t in range(ticks):
        st, _ = learn(st, p, inbox, t, cfg)
        if st.rules_version[0] > 0:
            return t
    return None


def test_patience_sets_when_a_stuck_robot_first_panics():
    """The first draw comes at the patience; under "restart" it is a rules event drawn
    or not, by default the first draw that changes fmax_g (tests/test_empty_events.py)."""
    restart = dict(survival="receive", panic_rate=None, empty_events="restart")
    soon = _first_panic(LearnerConfig(**restart, patience=5))
    late = _first_panic(LearnerConfig(**restart))
    assert soon == 5 and late == 30
    soon = _first_panic(LearnerConfig(survival="receive", panic_rate=None, patience=5))
    late = _first_panic(LearnerConfig(survival="receive", panic_rate=None))
    assert 5 <= soon < 30 <= late


def test_patience_and_readings_from_the_command_line():
    from daedalus.cli.worldopts import add_learner_options, learner_setup
    from world import scenario

    p = argparse.ArgumentParser()
    add_learner_options(p, default="receive")
    sc = scenario.load("corridor")
    _, lc = learner_setup(p.parse_args([]), sc)
    assert lc == LearnerConfig(survival="receive", panic_rate=None)  # today's
    _, lc = learner_setup(p.parse_args(["--patience", "10", "--mutation-reading", "per-allele",
                                        "--allele-sigma", "0.2", "--mutate-received",
                                        "--left-behind-cost", "3"]), sc)
    assert lc == LearnerConfig(survival="receive", panic_rate=None, **NEW)
    with pytest.raises(UserError, match="patience"):
        learner_setup(p.parse_args(["--patience", "0"]), sc)


def test_online_curves_take_learner_options():
    from observer.experiments.online import FIGURES, Curve

    c = Curve("x", "receive", 0.05, learner_options={"patience": 10})
    assert c.learner_config().patience == 10
    assert all(k.learner_options == {} for curves in FIGURES.values() for k in curves)


# ------------------------------------------------------------------ received rules
def _receive(lc, ticks=30):
    """Robot 0 stuck, robot 1 moves: robot 0 receives robot 1's robot-robot block (one
    that differs from its own, so that the receipt is a rules event)."""
    rules = np.tile(BASE, (2, 1))
    rr = LJ_SPEC.indices("rr")
    rules[1, rr] = (rules[1, rr] + MID[rr]) / 2
    cfg, st = _state(2, lc, rules=rules)
    pos = np.array([[0.0, 0.0], [40.0, 0.0]])
    p = _p(pos, np.array([[1000.0, 0.0]] * 2), np.array([[0.0, 0.0], [5.0, 0.0]]))
    vis = np.ones((1, 2, 2), bool)
    vis[0, [0, 1], [0, 1]] = False
    inbox = radio.empty_inbox(13)
    for t in range(ticks):
        st, out = learn(st, p, inbox, t, cfg)
        inbox = radio.route_stacked(out, vis)
    return st


def test_received_rules_are_mutated_at_the_receivers_rate_only_when_asked():
    rr = LJ_SPEC.indices("rr")
    # the range reading: every received allele moves, so the test cannot miss a mutation
    plain = _receive(LearnerConfig(survival="receive", panic_rate=None, patience=5,
                                   mutation="range"))
    assert plain.rules_version[0] > 0
    assert np.array_equal(plain.rules[0, rr], plain.rules[1, rr])  # copied unmutated
    lc = LearnerConfig(survival="receive", panic_rate=None, patience=5, mutate_received=True,
                       mutation="range")
    mut = _receive(lc)
    assert not np.array_equal(mut.rules[0, rr], mut.rules[1, rr])
    step = np.abs(mut.rules[0, rr] - mut.rules[1, rr]) / RANGE[rr]
    assert step.max() < 6 * 0.05  # at the receiver's 5%
    assert np.array_equal(mut.rules, _receive(lc).rules)  # deterministic
    other = np.setdiff1d(np.arange(13), rr)
    assert np.array_equal(mut.rules[0, other], plain.rules[0, other])


# ------------------------------------------------------------------ left behind
def _left_behind(cost, vel0=5.0):
    """Robot 0 hears 1 and 2, then (tick 2 on) hears nobody."""
    lc = LearnerConfig(survival="receive", panic_rate=None, left_behind_cost=cost)
    cfg, st = _state(3, lc)
    pos = np.array([[0.0, 0.0], [30.0, 10.0], [30.0, -10.0]])
    vel = np.array([[vel0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    p = _p(pos, np.array([[1000.0, 0.0]] * 3), vel)
    near = ~np.eye(3, dtype=bool)[None]
    apart = np.zeros((1, 3, 3), bool)
    apart[0, 1, 2] = apart[0, 2, 1] = True
    inbox = radio.empty_inbox(13)
    w = []
    for t in range(6):
        st, out = learn(st, p, inbox, t, cfg)
        w.append(st.worthiness.copy())
        inbox = radio.route_stacked(out, near if t == 0 else apart)
    return np.array(w)


def test_leaving_neighbours_behind_costs_worthiness():
    assert np.all(_left_behind(0.0) == 1000.0)  # the default: off
    w = _left_behind(7.0)
    assert np.all(w[:2] == 1000.0)
    assert w[2, 0] == 1000.0 - 2 * 7.0  # two neighbours lost while moving toward the goal
    assert np.all(w[2:, 1:] == 1000.0)  # robots 1 and 2 lost robot 0 but did not move
    assert np.all(w[3:, 0] == w[2, 0])  # once: nobody more is lost
    assert np.all(_left_behind(7.0, vel0=-5.0) == 1000.0)  # moving away: not penalised


# ------------------------------------------------------------------ ever reached
def test_engine_tracks_ever_at_goal_without_changing_the_run():
    from world import scenario
    from world.engine import BatchEngine

    sc = scenario.load("field", robots_count=8, obstacles_count=0, world_steps=400)
    eng = BatchEngine(sc, [2], BASE)
    seen = np.zeros((1, 8), bool)
    while not eng.done.all():
        res = eng.step()
        seen |= res.at_goal
        assert np.array_equal(eng.ever_at_goal, seen)
        assert np.all(eng.ever_at_goal >= eng.at_goal)
    assert seen.any()


def test_ever_at_goal_restarts_with_each_corridor_stage():
    from world import scenario
    from world.engine import BatchEngine

    sc = scenario.load("corridor", robots_count=6, obstacles_count=0, world_steps=700)
    eng = BatchEngine(sc, [2], BASE)
    opened = 0
    for _ in range(1500):
        res = eng.step()
        if res.closed and not eng.done[0]:
            opened += 1
            assert not eng.ever_at_goal.any()
        if eng.done.all():
            break
    assert opened >= 1
