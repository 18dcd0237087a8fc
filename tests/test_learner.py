"""DAEDALUS learner: locality through the medium, the two transports agree, set-up."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from agents import params, radio
from agents.genome import LENNARD_JONES, LJ_SPEC
from agents.learner import LearnerConfig, init_learner, initial_rules, learn, mutation_rates
from agents.mind import MindConfig, initial_state, mind_step
from agents.perception import Perception
from observer.batch import env_seeds
from world import medium, scenario
from world.engine import BatchEngine
from world.online import OnlineEngine, OnlineSetup, start_rules

RECEIVE = LearnerConfig(survival="receive", panic_rate=None, patience=5)


def _perception(pos, goal, vel, active=None, at_goal=None):
    n, d = pos.shape
    return Perception(
        velocity=vel, goal=goal - pos, robot_rel=np.zeros((n, 0, d)),
        robot_id=np.zeros((n, 0), np.int64), robot_spin=np.zeros((n, 0), np.int8),
        obstacle_rel=np.zeros((n, 0, d)), obstacle_radius=np.zeros((n, 0)),
        hit=np.zeros(n, bool), damaged=np.zeros(n, bool),
        at_goal=np.zeros(n, bool) if at_goal is None else at_goal,
        stage=np.zeros(n, np.int64), active=np.ones(n, bool) if active is None else active)


def _exchanges(pos, obstacles, radii, ticks=30):
    """Robot 0 is stuck (no motion), robot 1 moves toward the goal. Count rules received."""
    n = len(pos)
    cfg = MindConfig(law=LENNARD_JONES, learner=RECEIVE)
    base = params.load("lj", "lj-handset")
    state = init_learner(initial_state(np.arange(n), 7, np.tile(base, (n, 1)),
                                       mutation_rate=0.05), cfg)
    goal = np.array([[1000.0, 0.0]] * n)
    vel = np.array([[0.0, 0.0]] + [[5.0, 0.0]] * (n - 1))
    vis = medium.robot_visibility(pos[None], 75.0, obstacles[None], radii[None], True)
    inbox, got = radio.empty_inbox(LJ_SPEC.size), 0
    for t in range(ticks):
        state, out = learn(state, _perception(pos, goal, vel), inbox, t, cfg)
        inbox = radio.route_stacked(out, vis)
        got += int((inbox["rules"]["recv"] == 0).sum())
    return got, state


def test_no_neighbour_in_range_no_rules():
    got, state = _exchanges(np.array([[0.0, 0.0], [200.0, 0.0]]), np.zeros((0, 2)), np.zeros(0))
    assert got == 0
    # Stuck and alone, robot 0 panics (mutates its own robot-goal rules) instead.
    assert state.rules_version[0] > 0 and state.rules_version[1] == 0
    assert np.array_equal(state.rules[0, LJ_SPEC.indices("rr")],
                          state.rules[1, LJ_SPEC.indices("rr")])


def test_line_of_sight_blocked_stops_the_exchange():
    pos = np.array([[0.0, 0.0], [60.0, 0.0]])
    blocked, _ = _exchanges(pos, np.array([[30.0, 0.0]]), np.array([10.0]))
    assert blocked == 0
    clear, state = _exchanges(pos, np.array([[30.0, 40.0]]), np.array([10.0]))
    assert clear >= 1
    rr = LJ_SPEC.indices("rr")
    assert np.array_equal(state.rules[0, rr], state.rules[1, rr])


def _slice(p: Perception, k: int) -> Perception:
    return Perception(**{f: getattr(p, f)[k:k + 1] for f in p.__dataclass_fields__})


def _distributed_without_processes(sc, seed, setup, ticks):
    """The world process's tick, in memory: per-robot minds (N = 1), message maps routed
    by ``world.medium.route`` -- exactly what agents and the world exchange."""

    rules, rates = start_rules(sc, setup, seed)
    eng = BatchEngine(sc, [seed], rules[None], mode="reference")
    cfg = replace(eng.cfg, learner=setup.learner)
    n = eng.N
    minds = [init_learner(initial_state(np.array([k]), seed, rules[k:k + 1],
                                        eng.spin[0, k:k + 1], rates[k]), cfg) for k in range(n)]
    inbox: dict[int, list[dict]] = {}
    out = []
    for t in range(ticks):
        p = eng.perception(0)
        radio_vis = eng.visibility(0, sc.radio_range)
        commands = np.zeros((1, n, eng.D))
        outboxes = {}
        for k in range(n):
            minds[k], cmd, ob = mind_step(minds[k], _slice(p, k), inbox.get(k, []), t, cfg)
            commands[0, k] = cmd[0]
            msgs = radio.outbox_to_messages(ob)
            if msgs:
                outboxes[k] = msgs
        eng.apply(commands, np.ones((1, n), bool))
        inbox = medium.route(outboxes, radio_vis)
        out.append(eng.pos[0].copy())
    return out, minds


def _assert_batch_equals_minds(sc, seed, setup, ticks):
    """The online batch driver and per-robot minds with message maps: the same poses every
    tick, the same rules, worthiness and rates at the end; the batch engine, for more."""
    poses, minds = _distributed_without_processes(sc, seed, setup, ticks)
    oe = OnlineEngine(sc, [seed], setup)
    for t in range(ticks):
        oe.step()
        assert np.array_equal(oe.eng.pos[0], poses[t]), f"pose differs at tick {t + 1}"
    for k, m in enumerate(minds):
        assert np.array_equal(oe.state.rules[k], m.rules[0])
        assert oe.state.worthiness[k] == m.worthiness[0]
        assert oe.state.mutation_rate[k] == m.mutation_rate[0]
    return oe


@pytest.mark.parametrize("kind", ["receive", "obstacle-extended"])
def test_batch_learner_equals_per_robot_minds_with_message_maps(kind):
    sc = scenario.load("corridor", robots_count=12, world_steps=150)
    base = params.load("lj")
    lc = (LearnerConfig(survival="receive", panic_rate=None, patience=10) if kind == "receive"
          else LearnerConfig(copy_obstacle=True, survival="mutate", extended=True, patience=10))
    setup = OnlineSetup(base, lc, "heterogeneous")
    seed = env_seeds(4, 1)[0]
    ticks = 120
    oe = _assert_batch_equals_minds(sc, seed, setup, ticks)
    assert oe.exchanges > 0 or oe.state.rules_version.sum() > 0  # learning happened


def test_initial_rules_and_rates():
    base = params.load("lj")
    a = initial_rules(base, LENNARD_JONES, 5, 60, 0.01)
    assert a.shape == (60, 13) and np.array_equal(a, initial_rules(base, LENNARD_JONES, 5, 60))
    assert np.all(a >= LJ_SPEC.low) and np.all(a <= LJ_SPEC.high)
    assert not np.array_equal(a[0], a[1])
    assert np.abs(a - base).max() < 0.1 * (LJ_SPEC.high - LJ_SPEC.low).max()
    rates = mutation_rates(60, "heterogeneous")
    assert sorted(np.unique(rates, return_counts=True)[1].tolist()) == [12] * 5
    assert np.all(mutation_rates(10, 0.07) == 0.07)
    with pytest.raises(ValueError):
        mutation_rates(10, "mixed")


def test_config_round_trip_and_validation():
    c = LearnerConfig(survival="receive", extended=True)
    assert LearnerConfig.from_dict(c.to_dict()) == c
    for bad in ({"survival": "maybe"}, {"nope": 1}, {"patience": 0}):
        with pytest.raises((ValueError, TypeError)):
            LearnerConfig.from_dict({**c.to_dict(), **bad})


@pytest.mark.parametrize("kind", ["receive", "mutate"])
def test_batch_equals_per_robot_minds_with_issue_13_settings(kind):
    """Patience, the per-allele reading, mutated received rules and the left-behind
    penalty: the online batch driver and the per-robot minds still agree bit for bit."""
    sc = scenario.load("corridor", robots_count=12, world_steps=150)
    opts = dict(patience=10, mutation="per-allele" if kind == "receive" else "range",
                allele_sigma=0.2, mutate_received=True, left_behind_cost=5.0)
    lc = (LearnerConfig(survival="receive", panic_rate=None, **opts) if kind == "receive"
          else LearnerConfig(copy_obstacle=True, survival="mutate", extended=True, **opts))
    setup = OnlineSetup(params.load("lj"), lc, "heterogeneous")
    seed = env_seeds(4, 1)[0]
    ticks = 120
    oe = _assert_batch_equals_minds(sc, seed, setup, ticks)
    default = OnlineEngine(sc, [seed], OnlineSetup(params.load("lj"), replace(
        lc, mutation="range", mutate_received=False, left_behind_cost=0.0), "heterogeneous"))
    for _ in range(ticks):
        default.step()
    assert not np.array_equal(default.state.worthiness, oe.state.worthiness)
    assert kind == "receive" or not np.array_equal(default.state.rules, oe.state.rules)


# ------------------------------------------------------------------ "moving" means moving
@pytest.mark.parametrize("empty_events", ["ignore", "restart"])
def test_a_still_group_says_not_moving_and_panics_within_the_patience(empty_events):
    """Three still robots in range of each other (thesis §7.4: "not moving ... and has no
    moving neighbors" -> panic): none ever advertises itself as moving, so none asks
    another for rules, and each mutates its own robot-goal block: under "restart" once
    per patience, drawn or not; under "ignore" every tick from the patience on until a
    draw changes its rules, then not again within the patience."""
    n, patience = 3, 5
    cfg = MindConfig(law=LENNARD_JONES, learner=replace(RECEIVE, patience=patience,
                                                        empty_events=empty_events))
    base = params.load("lj", "lj-handset")
    state = init_learner(initial_state(np.arange(n), 7, np.tile(base, (n, 1)),
                                       mutation_rate=0.05), cfg)
    pos = np.array([[0.0, 0.0], [40.0, 0.0], [20.0, 30.0]])
    goal = np.array([[1000.0, 0.0]] * n)
    still = np.zeros((n, 2))
    vis = medium.robot_visibility(pos[None], 75.0, np.zeros((1, 0, 2)), np.zeros((1, 0)), True)
    rr = LJ_SPEC.indices("rr")
    inbox, panics, ticks = radio.empty_inbox(LJ_SPEC.size), np.zeros(n, np.int64), 30
    changes = []
    for t in range(ticks):
        before, rv = state.rules.copy(), state.rules_version.copy()
        state, out = learn(state, _perception(pos, goal, still), inbox, t, cfg)
        assert out["beacon"]["mv"].size == n and not out["beacon"]["mv"].any(), t
        assert out["req"]["to"].size == 0, f"a still robot asked a still one at tick {t}"
        # a panic is a robot-goal mutation (rules version + 1; per allele at 5% it may
        # leave every allele as it was); nothing is received
        panics += state.rules_version - rv
        assert np.array_equal(state.rules[:, rr], before[:, rr])
        changed = np.any(state.rules != before, axis=1)
        inbox = radio.route_stacked(out, vis)
        if empty_events == "restart":
            assert np.all(state.rules_version - rv >= changed)
            if t == patience:  # stuck from tick `patience` on (age counts from 0)
                assert np.all(panics == 1), "every still robot panics within the patience"
            continue
        assert np.array_equal(state.rules_version - rv, changed.astype(np.int64)), t
        changes.append(changed)
    if empty_events == "restart":
        assert np.all(panics == len(range(patience, ticks, patience)))
        return
    ticks_of = [np.nonzero(np.array(changes)[:, i])[0] for i in range(n)]
    for i, at in enumerate(ticks_of):
        assert at.size >= 1 and at[0] >= patience, (i, at)
        assert np.all(np.diff(at) >= patience), (i, at)  # the patience restarts


def test_a_moving_robot_says_so_at_once_and_a_robot_at_the_goal_too():
    n = 3
    cfg = MindConfig(law=LENNARD_JONES, learner=RECEIVE)
    base = params.load("lj", "lj-handset")
    state = init_learner(initial_state(np.arange(n), 7, np.tile(base, (n, 1))), cfg)
    pos = np.zeros((n, 2))
    goal = np.array([[1000.0, 0.0]] * n)
    vel = np.array([[5.0, 0.0], [-5.0, 0.0], [0.0, 0.0]])  # toward, away, still
    at_goal = np.array([False, False, True])
    inbox = radio.empty_inbox(LJ_SPEC.size)
    for t in range(3):
        state, out = learn(state, _perception(pos, goal, vel, at_goal=at_goal), inbox, t, cfg)
    # within the patience (5 ticks): "stuck" is not decided yet, "moving" already is
    assert out["beacon"]["mv"].tolist() == [True, False, True]
