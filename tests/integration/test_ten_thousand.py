"""10,000 robots distributed: twenty hosts of 500, every robot its own mind, state, join
and liveliness token; a few ticks, the final poses equal to the batch engine's."""

from __future__ import annotations

import numpy as np
import pytest

from agents import params
from observer.batch import env_seeds
from tests.integration.harness import Cluster, wait_until
from world import scenario
from world.engine import BatchEngine

pytestmark = [pytest.mark.integration, pytest.mark.slow]
ROBOTS, PER_HOST, TICKS, SEED = 10_000, 500, 5, 4


@pytest.mark.timeout(1200)
def test_ten_thousand_robots_in_hosts_equal_the_batch_engine(tmp_path):
    hosts = [f"{a}-{a + PER_HOST - 1}" for a in range(0, ROBOTS, PER_HOST)]  # open, as the bench
    c = Cluster(tmp_path, robots=ROBOTS, scenario="swarm", seed=SEED, max_ticks=TICKS,
                hosts=tuple(hosts),
                extra_world=["--join-timeout", "600", "--deadline", "60", "--insecure"])
    try:
        # hosts connect once the world has declared its 10,000 robots' keys (its waiting
        # line): declarations made while twenty sessions listen cost the router far more
        log = c.logs / "world.log"
        wait_until(lambda: "waiting for agents:" in log.read_text(), 600,
                   "the world to declare its keys")
        for h in hosts:
            c.start_host(h, "--join-timeout", "600")
        summary = c.wait_world(timeout=900)
        assert summary["world_ticks"] == TICKS and summary["coasted"] == 0
        assert summary["joins"] == ROBOTS and summary["invalid_messages"] == 0
        rec = c.record()
        got = rec.positions()
        sc = scenario.load("swarm", robots_count=ROBOTS)
        eng = BatchEngine(sc, env_seeds(SEED, 1), params.load("lj", sc.controller_rules),
                          mode="kernel")
        for _ in range(TICKS):
            eng.step()
        assert np.array_equal(eng.pos[0], got[-1])
        wait_until(lambda: all(p.poll() is not None for p in c.procs.values()), 120,
                   "the hosts to end with the run")
    finally:
        c.close()
