"""An agent and a world that comes back: the new incarnation is noticed at once, and a
learning mind goes back to the tick the resumed world continues from (no processes:
the agent's handlers are called as the loop would call them)."""

from __future__ import annotations

import asyncio

import numpy as np

from agents import params
from agents.genome import LENNARD_JONES
from agents.learner import LearnerConfig
from agents.mind import MindConfig, initial_state
from agents.mind_config import mind_config_map
from agents.process import Agent
from agents.protocol.messages import JoinReply, PerceptionMsg, StatusMsg
from agents.snapshots import MindHistory

RUN = "r"
LEARNS = MindConfig(law=LENNARD_JONES, learner=LearnerConfig(survival="receive",
                                                               panic_rate=None, patience=5))


def _reply(world: int, tick: int) -> JoinReply:
    rules = params.load("lj", "lj-handset")
    return JoinReply(True, RUN, 0, seed=5, tick=tick, n_robots=3, dim=2,
                     mind=mind_config_map(LEARNS), rules=rules, world=world,
                     mutation_rate=0.05)


def _perception(tick: int) -> bytes:
    """Robot 0 alone, far from its goal, not moving: its learner's smoothed speed and
    stuck counter change every tick."""
    return PerceptionMsg(RUN, tick, 0, 3, np.zeros(2), np.array([50.0, 0.0]),
                         np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros(0, np.int8),
                         np.zeros((0, 2)), np.zeros(0), 8, 0).encode()


def _agent() -> Agent:
    a = Agent(RUN, 0, "tcp/127.0.0.1:1")
    a._stop = asyncio.Event()
    a._world_gone = False
    a._pub = None
    return a


def _learner_state(a: Agent) -> dict:
    return {k: v.copy() for k, v in a.state.learner.items()}


def test_a_status_from_another_world_incarnation_means_rejoin_now():
    a = _agent()
    a._adopt(_reply(world=11, tick=0))
    a._on_status(StatusMsg(RUN, "running", 4, world=11).encode())
    assert a._world_gone is False
    a._last_seen = 0.0
    a._on_status(StatusMsg(RUN, "waiting", 2, world=12).encode())
    assert a._world_gone == "restarted"
    assert a._last_seen == 0.0, "a new world's status must not pass for the old one's voice"


def test_a_mind_goes_back_to_the_tick_the_resumed_world_continues_from():
    a = _agent()
    a._adopt(_reply(world=11, tick=0))
    minds = {}
    for t in range(12):
        minds[t] = _learner_state(a)
        assert a.answer_msg(_perception(t)) is not None
    a._on_status(StatusMsg(RUN, "running", 12, world=11, checkpoint=6).encode())
    assert a.history.keep_from == 6 and len(a.history) == 6  # ticks 6..11 are kept
    a._adopt(_reply(world=12, tick=8))  # the new world resumed from its checkpoint at 8
    assert a.rolled_back == [(11, 8)]
    got = _learner_state(a)
    assert all(np.array_equal(got[k], minds[8][k]) for k in got)
    assert any(not np.array_equal(got[k], minds[11][k]) for k in got), "nothing to go back on"


def test_a_rejoin_to_the_same_world_keeps_the_mind():
    a = _agent()
    a._adopt(_reply(world=11, tick=0))
    for t in range(5):
        a.answer_msg(_perception(t))
    before = _learner_state(a)
    a._adopt(_reply(world=11, tick=3))  # the same world (a cut link): no going back
    assert a.rolled_back == []
    assert all(np.array_equal(v, before[k]) for k, v in _learner_state(a).items())


def test_history_keeps_only_what_a_resumed_world_can_ask_for():
    h = MindHistory(max_kept=4)
    s = initial_state(np.array([0]), 1, np.ones((1, 3)))
    for t in range(10):
        s.worthiness[:] = t
        h.keep(t, s)
    assert len(h) == 4 and h.newest() == 9  # bounded
    h.checkpointed(8)
    assert len(h) == 2 and h.before(7) is None
    back = h.before(8)
    assert back.worthiness[0] == 8
    back.worthiness[:] = -1  # a copy: the kept mind is untouched
    assert h.before(8).worthiness[0] == 8
    h.keep(5, s)  # older than the checkpoint: never asked for again
    assert h.before(5) is None


def test_the_status_of_the_world_being_joined_does_not_send_the_agent_back_again():
    """The resumed world's status says "another world" until its join reply arrives: heard
    again while the join is on its way, it must not call for a second rejoin (which took
    a learning robot off its tick beside the uninterrupted run: the five-kills test)."""
    a = _agent()
    a._adopt(_reply(world=11, tick=0))
    a._on_status(StatusMsg(RUN, "waiting", 2, world=12).encode())
    assert a._world_gone == "restarted"
    a._world_gone = False  # supervise: the body stopped, a join on its way
    a._on_status(StatusMsg(RUN, "waiting", 2, world=12).encode())
    a._adopt(_reply(world=12, tick=8))
    assert a._world_gone is False and a.world == 12


def test_a_third_world_heard_while_joining_still_sends_the_agent_back():
    a = _agent()
    a._adopt(_reply(world=11, tick=0))
    a._on_status(StatusMsg(RUN, "waiting", 2, world=13).encode())
    a._adopt(_reply(world=12, tick=8))
    assert a._world_gone == "restarted"
