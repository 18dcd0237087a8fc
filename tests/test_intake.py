"""The world's action intake: a host's bundle (rows, array rules) and robots on their own
keys (one at a time) follow the same rules and leave the same state, whatever the mix of
joined, stale, never-joined, missed and already-answered robots and of tick numbers."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.params import load as load_params
from agents.protocol.bundle import decode_action_columns, encode_actions
from agents.protocol.messages import ActionMsg
from world import scenario
from world.process import MAX_MISSED, World, WorldOptions

N = 8


def _world(host: str | None, state: dict) -> World:
    sc = scenario.load("corridor", robots_count=N)
    w = World(WorldOptions(scenario=sc, run="in", seed=1, rules=load_params("lj")))
    for k in range(N):
        w._set_host(k, host)
    w.joined[:] = state["joined"]
    w.ever_joined[:] = state["joined"] | state["ever"]
    w.missed[:] = np.where(state["back"], MAX_MISSED, 0)
    w.table.begin(np.nonzero(state["waiting"])[0])
    return w


def _actions(state: dict) -> list[ActionMsg]:
    return [ActionMsg("in", int(state["ticks"][k]), k, [0.01 * k, -0.02],
                      worthiness=float(k), mutation_rate=0.1, rules_version=k, stuck=k % 2 == 0,
                      outbox=[{"k": "req", "to": -1, "what": "rr"}] if k % 3 == 0 else [])
            for k in range(N) if state["send"][k]]


def _after(w: World) -> tuple:
    t = w.table
    return (t.got.tolist(), t.cmd.tolist(), t.w.tolist(), t.rv.tolist(), t.stuck.tolist(),
            sorted(t.outboxes), t.waiting.tolist(), t.n_waiting, w._answered.is_set(),
            w.stats.late, dict(w.stats.invalid), np.isfinite(t.lat).tolist(),
            (w.last_heard > 0).tolist())


masks = st.lists(st.booleans(), min_size=N, max_size=N).map(np.array)


@settings(max_examples=60, deadline=None)
@given(joined=masks, ever=masks, back=masks, waiting=masks, send=masks,
       late_tick=st.booleans())
def test_a_bundle_and_own_keys_take_the_same_actions(joined, ever, back, waiting, send,
                                                       late_tick):
    state = {"joined": joined, "ever": ever, "back": back, "waiting": waiting & joined,
             "send": send, "ticks": np.full(N, 1 if late_tick else 0)}
    own, hosted = _world(None, state), _world("h", state)
    actions = _actions(state)
    for a in actions:
        own._take_action(a.id, a)
    if actions:
        cols, refused = decode_action_columns(encode_actions("in", actions[0].tick, "h", actions),
                                              "in", "h", N, 2, 1.0)
        assert not refused
        hosted._take_rows("h", cols)
    assert _after(own) == _after(hosted)


def test_a_second_answer_in_one_tick_is_late_on_both_roads():
    state = {"joined": np.ones(N, bool), "ever": np.ones(N, bool), "back": np.zeros(N, bool),
             "waiting": np.ones(N, bool), "send": np.ones(N, bool), "ticks": np.zeros(N)}
    own, hosted = _world(None, state), _world("h", state)
    actions = _actions(state)
    cols, _ = decode_action_columns(encode_actions("in", 0, "h", actions), "in", "h", N, 2, 1.0)
    for _ in range(2):
        for a in actions:
            own._take_action(a.id, a)
        hosted._take_rows("h", cols)
    assert own.stats.late == hosted.stats.late == N
    assert own._answered.is_set() and hosted._answered.is_set()
    assert _after(own) == _after(hosted)


def test_the_integration_reads_the_table():
    """Robots that answered move by their command; the others coast and count missed."""
    state = {"joined": np.ones(N, bool), "ever": np.ones(N, bool), "back": np.zeros(N, bool),
             "waiting": np.ones(N, bool), "send": np.arange(N) < 5, "ticks": np.zeros(N)}
    w = _world(None, state)
    for a in _actions(state):
        a.outbox = []  # no radio to route here
        w._take_action(a.id, a)
    w._telemetry = lambda res: None  # no session here to publish on
    w._integrate(0, None)
    assert w.missed.tolist() == [0] * 5 + [1] * 3
    assert w.stats.coasted == 3 and w.rules_version[:5].tolist() == [0, 1, 2, 3, 4]
    assert w.stuck[:5].tolist() == [True, False, True, False, True]
    w.table.begin(np.arange(N))  # the next tick starts from nothing; latencies are kept
    assert not w.table.got.any() and len(w.latencies) == 5
    assert [len(x) for x in w.robot_latencies] == [1] * 5 + [0] * 3
