"""A world that writes no tick (waiting for agents, compiling, paused) still hands its
record's events to the OS at its once-a-second heartbeat, so that a reader of the record
(replay, report, a test waiting for a join) sees them without waiting for tick 0."""

from __future__ import annotations

from agents.params import load as load_params
from world import scenario
from world.process import World, WorldOptions
from world.record import read


def _kinds(run_dir) -> list[str]:
    return [e["kind"] for e in read(run_dir).events]


def test_an_event_is_on_disk_after_the_next_heartbeat(tmp_path):
    sc = scenario.load("corridor", robots_count=2)
    w = World(WorldOptions(scenario=sc, run="fl", seed=2, rules=load_params("lj"),
                           run_dir=tmp_path))
    w._open_record()
    w.record.flush()  # the header
    w.record.flush_every = 3600.0  # no write-triggered flush in this test, however slow
    w._event("join", 0, pid=1)
    assert _kinds(tmp_path) == []  # buffered: no tick was written after it
    w._publish_status()
    assert _kinds(tmp_path) == ["join"]
    w._close_record()
