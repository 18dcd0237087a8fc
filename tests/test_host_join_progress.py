"""A host's robots wait for a busy world together: the first join of a robot gives up
only when the world (seen on the router) has admitted none of its host's robots for
the bound, so the last robots of a 10,000-robot join are not lost to a world that is
still admitting the first ones. A robot alone in its process keeps its own bound."""

from __future__ import annotations

import asyncio
import time

import agents.process as process
from agents.host import Host
from agents.lifecycle import JoinProgress
from agents.process import Agent

BOUND = 0.4  # s: the seen world's join bound, shortened for the test


def _first_join(agent: Agent, progress_for: float, monkeypatch,
                seen_here: bool = True) -> tuple[int | None, float]:
    """Run ``agent``'s first join against a world that never answers it but is seen
    (by this robot's own liveliness query if ``seen_here``), while another robot of the
    host is admitted every 0.1 s for ``progress_for`` s; (exit code, seconds until it
    gave up)."""
    monkeypatch.setattr(process, "SEEN_JOIN_TIMEOUT", BOUND)
    monkeypatch.setattr(process, "live_runs", lambda *a, **k: ["r"] if seen_here else [])
    monkeypatch.setattr(Agent, "_query_join", lambda self, session, payload: [])
    monkeypatch.setattr(Agent, "_no_world", lambda self, session, seen, waited: "gave up")

    async def main():
        loop = asyncio.get_running_loop()
        stopper = asyncio.ensure_future(asyncio.Event().wait())

        never = asyncio.Event()  # the pace of the other robots' admissions: 0.1 s

        async def others_admitted():
            end = time.monotonic() + progress_for
            while time.monotonic() < end:
                if agent.join_progress is not None:
                    agent.join_progress.last = time.monotonic()
                    agent.join_progress.seen = True
                try:
                    await asyncio.wait_for(never.wait(), timeout=0.1)
                except asyncio.TimeoutError:
                    pass

        feeder = asyncio.ensure_future(others_admitted())
        t0 = time.monotonic()
        code = await agent._join(None, loop, stopper, bounded=True)
        took = time.monotonic() - t0
        feeder.cancel()
        stopper.cancel()
        return code, took

    return asyncio.run(main())


def test_a_hosted_robot_waits_while_its_host_is_being_admitted(monkeypatch):
    agent = Agent("r", 3, "tcp/127.0.0.1:1", join_timeout=0.2)
    agent.join_progress = JoinProgress()
    code, took = _first_join(agent, 2.0, monkeypatch)
    assert code == 2 and agent.exit_reason == "gave up"
    assert took >= 2.0 + BOUND - 0.15, took  # the bound counts from the last admission
    assert took < 2.0 + BOUND + 2.0, took


def test_a_hosted_robot_takes_the_world_for_seen_when_its_host_has(monkeypatch):
    """Its own liveliness query answered nothing in time (a router busy with thousands
    of joins): another robot of the host saw the world, so the seen bound holds."""
    agent = Agent("r", 3, "tcp/127.0.0.1:1", join_timeout=0.05)
    agent.join_progress = JoinProgress()
    code, took = _first_join(agent, 1.0, monkeypatch, seen_here=False)
    assert code == 2 and took >= 1.0 + BOUND - 0.15, took


def test_a_robot_alone_keeps_its_own_bound(monkeypatch):
    agent = Agent("r", 3, "tcp/127.0.0.1:1", join_timeout=0.2)
    code, took = _first_join(agent, 2.0, monkeypatch)
    assert code == 2 and took < 2.0, took  # no host: others' admissions do not count


def test_a_host_gives_its_robots_one_progress():
    host = Host("r", [4, 5, 6], "tcp/127.0.0.1:1")
    progress = {id(r.join_progress) for r in host.robots.values()}
    assert len(progress) == 1 and None not in {r.join_progress for r in host.robots.values()}
