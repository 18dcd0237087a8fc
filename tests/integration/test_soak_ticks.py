"""The callback tick path under load: long lockstep runs, and a congested router.

Slow (``pytest -m slow tests/integration/test_soak_ticks.py``): 100 agent processes
ticking on their callback threads for 10,000 ticks, and 100 agents beside a flood (a
1 MB message on another key every 20 ms) to a slow observer. Each must end with every
tick answered by every agent (nothing coasted, nothing late, no invalid message), the
world and every agent exiting on their own, and every wait bounded.
"""

from __future__ import annotations

import json
import threading
import time

import pytest

from tests.integration.harness import wait_until
from tests.integration.test_distributed import cluster_factory  # noqa: F401 (fixture)

pytestmark = [pytest.mark.integration, pytest.mark.slow]
zenoh = pytest.importorskip("zenoh")


def _config(endpoint: str):
    c = zenoh.Config()
    c.insert_json5("mode", json.dumps("client"))
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("scouting/gossip/enabled", "false")
    c.insert_json5("connect/endpoints", json.dumps([endpoint]))
    return c


def _all_answered(summary: dict, ticks: int) -> None:
    assert summary["world_ticks"] == ticks, summary
    assert summary["coasted"] == 0 and summary["late_actions"] == 0, summary
    assert summary["invalid_messages"] == 0, summary


@pytest.mark.timeout(1800)
def test_100_agents_10000_ticks_on_the_callback_thread(cluster_factory):  # noqa: F811
    ticks = 10_000
    c = cluster_factory(robots=100, scenario="field", max_ticks=ticks,
                        extra_world=["--steps", str(ticks + 10)])
    c.start_agents(range(100))
    t0 = time.monotonic()
    summary = c.wait_world(timeout=1500)
    print(f"\n100 agents x {ticks} ticks in {time.monotonic() - t0:.0f} s")
    _all_answered(summary, ticks)
    for p in c.procs.values():
        assert p.wait(timeout=30) == 0


@pytest.mark.timeout(1200)
def test_100_agents_beside_a_flood_to_a_slow_observer(cluster_factory):  # noqa: F811
    """A 1 MB message every 20 ms on a telemetry key, to an observer whose callback takes
    50 ms per sample (its queue fills and the router's link to it backs up): the agents'
    lockstep is not held up, every tick is answered."""
    ticks = 2_000
    c = cluster_factory(robots=100, scenario="field", max_ticks=ticks,
                        extra_world=["--steps", str(ticks + 10)])
    observer = zenoh.open(_config(c.endpoint))
    flooder = zenoh.open(_config(c.endpoint))
    stop = threading.Event()
    seen = [0]

    def slow(sample) -> None:
        seen[0] += 1
        time.sleep(0.05)  # the observer's slowness itself (the load), not a wait

    sub = observer.declare_subscriber(f"daedalus/{c.run}/telemetry/**", slow)
    pub = flooder.declare_publisher(f"daedalus/{c.run}/telemetry/flood",
                                    congestion_control=zenoh.CongestionControl.BLOCK)
    blob = b"\0" * (1 << 20)

    def flood() -> None:
        while not stop.is_set():
            pub.put(blob)  # BLOCK: waits (bounded by Zenoh's wait_before_close) when full
            stop.wait(0.02)

    th = threading.Thread(target=flood, daemon=True)
    th.start()
    try:
        wait_until(lambda: seen[0] > 0, 60, "the flood to reach the observer")
        c.start_agents(range(100))
        summary = c.wait_world(timeout=900)
    finally:
        stop.set()
        th.join(timeout=30)
        sub.undeclare()
        pub.undeclare()
        observer.close()
        flooder.close()
    print(f"\nthe slow observer took {seen[0]} samples; world: {summary['world_ticks']} ticks "
          f"at {summary['mean_ticks_per_s']:.1f}/s")
    assert not th.is_alive(), "the flood's put hung past every bound"
    _all_answered(summary, ticks)
    for p in c.procs.values():
        assert p.wait(timeout=30) == 0
