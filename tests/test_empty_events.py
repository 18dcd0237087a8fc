"""A rules event is a change of the rules a robot acts by (thesis 1183: stuck robots
"rapidly mutate"): an empty draw, a draw on an allele the goal model ignores, and a reply
equal to the robot's own block restart nothing; ``empty_events="restart"`` keeps the
earlier reading."""

from __future__ import annotations

import numpy as np
import pytest

from agents import laws, params, radio
from agents.genome import LENNARD_JONES, LJ_SPEC
from agents.learner import LearnerConfig, init_learner, learn, mutate_block
from agents.mind import MindConfig, initial_state
from agents.perception import Perception

GR = LJ_SPEC.indices("gr")
RR = LJ_SPEC.indices("rr")
PANIC = dict(survival="receive", panic_rate=None, patience=5)  # Ch. 7: own rate, 5%


def _p(pos, vel):
    n, d = pos.shape
    return Perception(
        velocity=vel, goal=np.array([[1000.0, 0.0]] * n) - pos,
        robot_rel=np.zeros((n, 0, d)), robot_id=np.zeros((n, 0), np.int64),
        robot_spin=np.zeros((n, 0), np.int8), obstacle_rel=np.zeros((n, 0, d)),
        obstacle_radius=np.zeros((n, 0)), hit=np.zeros(n, bool), damaged=np.zeros(n, bool),
        at_goal=np.zeros(n, bool), stage=np.zeros(n, np.int64), active=np.ones(n, bool))


def _lone(lc, model, ticks=200):
    """A lone robot standing still; per tick: (rules before, rules version after, age)."""
    cfg = MindConfig(law=LENNARD_JONES, learner=lc, goal_model=model)
    st = init_learner(initial_state(np.arange(1), 7, params.load("lj")[None],
                                    mutation_rate=0.05), cfg)
    inbox, rows = radio.empty_inbox(LJ_SPEC.size), []
    p = _p(np.zeros((1, 2)), np.zeros((1, 2)))
    for t in range(ticks):
        before = st.rules.copy()
        st, _ = learn(st, p, inbox, t, cfg)
        rows.append((before, int(st.rules_version[0]), int(st.learner.age[0]), st.rules.copy()))
    return rows


def _draw_changes(rules, tick, model, lc):
    """Whether the panic's draw at ``tick`` changes an allele the forces read."""
    new = mutate_block(rules, LENNARD_JONES, "gr", np.array([0.05]), 7, np.arange(1), tick,
                       0, lc.mutation, lc.allele_sigma)
    used = laws.acted_alleles(LJ_SPEC.size, LJ_SPEC.block, model)
    return bool((new[0, used] != rules[0, used]).any())


@pytest.mark.parametrize("model", [laws.GOAL_CONSTANT, laws.GOAL_PARTICLE])
def test_a_stuck_robot_whose_draw_is_empty_draws_again_next_tick(model):
    lc = LearnerConfig(**PANIC)
    rows = _lone(lc, model)
    version, empty_seen = 0, 0
    for t, (before, rv, age, after) in enumerate(rows):
        if t < lc.patience:
            assert rv == 0 and np.array_equal(after, before)
            continue
        stuck_now = rows[t - 1][2] >= lc.patience - 1  # age counts the ticks since a change
        if not stuck_now:
            assert rv == version
            continue
        if _draw_changes(before, t, model, lc):
            version += 1
            assert rv == version and age == 0, t  # a change: the patience restarts
        else:
            empty_seen += 1
            assert rv == version and np.array_equal(after, before), t  # nothing happened
            assert age == rows[t - 1][2] + 1, t  # and the patience runs on
    assert version >= 2 and empty_seen >= 5  # the case holds both kinds of draws


def test_a_draw_on_an_ignored_allele_is_empty():
    """Under the constant goal model the goal block is fmax_g alone: a panic whose draw
    picks eps_g, c_g or d_g only leaves the rules as they were; under particle it moves
    them."""
    lc = LearnerConfig(**PANIC)
    const = laws.acted_alleles(LJ_SPEC.size, LJ_SPEC.block, laws.GOAL_CONSTANT)
    assert const[GR].tolist() == [False, False, False, True] and const[RR].all()
    # the ticks whose draw moves an ignored goal allele but not fmax_g
    rules = params.load("lj")[None]
    ignored_only = []
    for t in range(lc.patience, 400):
        new = mutate_block(rules, LENNARD_JONES, "gr", np.array([0.05]), 7, np.arange(1), t,
                           0, lc.mutation, lc.allele_sigma)
        moved = new[0] != rules[0]
        if moved[GR[:3]].any() and not moved[GR[3]]:
            ignored_only.append(t)
    assert ignored_only, "the case needs such a draw"
    t = ignored_only[0]
    for model, changes in ((laws.GOAL_CONSTANT, False), (laws.GOAL_PARTICLE, True)):
        cfg = MindConfig(law=LENNARD_JONES, learner=lc, goal_model=model)
        st = init_learner(initial_state(np.arange(1), 7, rules.copy(), mutation_rate=0.05),
                          cfg)
        st.learner.age[0] = lc.patience + 1  # stuck now, and has been
        st.learner.prev_stage[0] = 0
        st, _ = learn(st, _p(np.zeros((1, 2)), np.zeros((1, 2))), radio.empty_inbox(13), t,
                      cfg)
        assert bool(st.rules_version[0] == 1) is changes
        assert (not np.array_equal(st.rules, rules)) is changes


def _pair(lc, teacher_rr=None, ticks=40):
    """Robot 0 stands still beside robot 1, which moves toward the goal: robot 0 asks
    robot 1 for its robot-robot block. Per tick robot 0's (version, age, requests)."""
    cfg = MindConfig(law=LENNARD_JONES, learner=lc)
    rules = np.tile(params.load("lj"), (2, 1))
    if teacher_rr is not None:
        rules[1, RR] = teacher_rr
    st = init_learner(initial_state(np.arange(2), 7, rules, mutation_rate=0.05), cfg)
    p = _p(np.array([[0.0, 0.0], [40.0, 0.0]]), np.array([[0.0, 0.0], [5.0, 0.0]]))
    vis = np.ones((1, 2, 2), bool)
    vis[0, [0, 1], [0, 1]] = False
    inbox, rows = radio.empty_inbox(13), []
    for t in range(ticks):
        st, out = learn(st, p, inbox, t, cfg)
        asked = int((out["req"]["send"] == 0).sum())
        rows.append((int(st.rules_version[0]), int(st.learner.age[0]), asked))
        inbox = radio.route_stacked(out, vis)
    return rows, st


def test_a_receipt_identical_to_its_own_block_leaves_the_patience_running():
    rows, st = _pair(LearnerConfig(**PANIC))
    assert sum(r[2] for r in rows) >= 3  # it asked again and again
    assert all(r[0] == 0 for r in rows)  # never a rules event
    assert [r[1] for r in rows] == list(range(len(rows)))  # the patience never restarted
    assert np.array_equal(st.rules[0], st.rules[1])
    # the earlier reading: each request and reply restarts the patience
    rows, _ = _pair(LearnerConfig(**PANIC, empty_events="restart"))
    assert rows[-1][0] > 0 and min(r[1] for r in rows[PANIC["patience"]:]) == 0


def test_a_receipt_that_differs_is_a_rules_event():
    mid = (LJ_SPEC.low[RR] + LJ_SPEC.high[RR]) / 2
    rows, st = _pair(LearnerConfig(**PANIC), teacher_rr=mid)
    assert rows[-1][0] == 1  # received once; then it moves by the same block as its teacher
    assert np.array_equal(st.rules[0, RR], mid)


def test_the_setting_is_validated():
    with pytest.raises(ValueError, match="empty_events"):
        LearnerConfig(empty_events="sometimes")
    assert LearnerConfig().empty_events == "ignore"
    assert LearnerConfig.from_dict({"empty_events": "restart"}).empty_events == "restart"


def test_reflected_bounds_keep_a_draw_past_the_bound():
    """Fig 4.2's "boundary checking": clipping a draw past fmax_g's lower bound leaves the
    allele on the bound (no change); reflecting moves it back inside by the overshoot."""
    from agents.mutation import bounded

    low, high = np.array([1.0]), np.array([5.0])
    x = np.array([[0.7], [5.4], [3.0], [-9.0]])
    assert bounded(x, low, high, "clip").ravel().tolist() == [1.0, 5.0, 3.0, 1.0]
    got = bounded(x, low, high, "reflect").ravel()
    assert np.allclose(got, [1.3, 4.6, 3.0, 1.0])  # the last overshoots both: clipped
    with pytest.raises(ValueError, match="mutation_bounds"):
        LearnerConfig(mutation_bounds="wrap")
