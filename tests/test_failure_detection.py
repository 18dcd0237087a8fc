"""The world's own failure detector, beside Zenoh's lease, and the router's runtime size.

Zenoh closes a vanished peer's link at its lease on a receive-runtime worker that then
blocks for the TCP linger (10 s): with too few workers, a cut of many links at once
stalls the router and later leases are missed (tests/integration/test_multihost.py
cuts a host's cable). The world sizes that runtime, and declares dead an agent that
stays silent past ``death_after`` while others are heard."""

from __future__ import annotations

import time

import pytest

from agents.params import load as load_params
from agents.protocol.messages import ActionMsg
from agents.protocol.transport import AGENT_ENV, size_router_runtime
from world import scenario
from world.process import MAX_MISSED, World, WorldOptions


def _world(robots: int = 4, death_after: float = 10.0) -> World:
    sc = scenario.load("corridor", robots_count=robots)
    rules = load_params("lj")
    w = World(WorldOptions(scenario=sc, run="fd", seed=1, rules=rules,
                           death_after=death_after))
    w.joined[:] = True
    w.ever_joined[:] = True
    return w


def test_a_silent_agent_is_buried_while_the_others_answer():
    w = _world()
    now = time.monotonic()
    w.last_heard[:] = now
    w.last_heard[2] = now - 11.0
    w.missed[2] = MAX_MISSED
    w._bury_the_silent()
    assert w.joined.tolist() == [True, True, False, True]
    death = [e for e in w.events if e["kind"] == "death"]
    assert [(e["id"], e["cause"]) for e in death] == [(2, "silent")]


@pytest.mark.parametrize("missed, silent_for", [(MAX_MISSED - 1, 60.0), (MAX_MISSED, 9.0)])
def test_not_buried_before_both_limits(missed, silent_for):
    """A paused world ages the clock but misses no tick; a slow answer misses ticks."""
    w = _world()
    now = time.monotonic()
    w.last_heard[:] = now
    w.last_heard[1] = now - silent_for
    w.missed[1] = missed
    w._bury_the_silent()
    assert w.joined.all() and w.stats.deaths == 0


def test_nobody_is_buried_when_the_whole_swarm_is_silent():
    """Everyone silent at once is the world's own receive stalling, not four deaths."""
    w = _world()
    w.last_heard[:] = time.monotonic() - 30.0
    w.missed[:] = MAX_MISSED
    w._bury_the_silent()
    assert w.joined.all()


def test_router_runtime_gets_a_worker_per_session(monkeypatch):
    monkeypatch.delenv("ZENOH_RUNTIME", raising=False)
    assert size_router_runtime(60) == "(rx: (worker_threads: 62))"
    # the agents' one-worker setting, inherited: rx raised, the others kept
    monkeypatch.setenv("ZENOH_RUNTIME", AGENT_ENV["ZENOH_RUNTIME"])
    text = size_router_runtime(10)
    assert text.startswith("(rx: (worker_threads: 12), app: (worker_threads: 1)")
    assert text.count("rx:") == 1 and "net: (worker_threads: 1)" in text
    # a larger rx the user chose is kept; the count is bounded
    monkeypatch.setenv("ZENOH_RUNTIME", "(rx: (worker_threads: 99))")
    assert size_router_runtime(10) == "(rx: (worker_threads: 99))"
    monkeypatch.delenv("ZENOH_RUNTIME")
    assert size_router_runtime(10_000) == "(rx: (worker_threads: 256))"


def test_an_action_in_flight_from_an_agent_gone_is_late_not_invalid():
    """An agent's last action may arrive after its token dropped (it left, or the run
    ended): stale, counted late; an action from an id that never joined is invalid."""
    w = _world()
    w.ever_joined[3] = False
    w.joined[2:] = False
    for k in (2, 3):
        w._take_action(k, ActionMsg("fd", 0, k, [0.1, 0.0]))
    assert w.stats.late == 1
    assert dict(w.stats.invalid) == {"action from an agent that has not joined": 1}
    assert not w.table.got.any()
