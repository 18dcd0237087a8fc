"""Memory soak: 20 learning agents for 30 minutes (``pytest -m soak -s``; never in CI).

Samples every agent's and the world's resident memory after a warm-up and at the end
and prints the growth per process. ``DAEDALUS_SOAK_MINUTES`` shortens it.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from tests.integration.harness import wait_until
from tests.integration.test_distributed import cluster_factory  # noqa: F401 (fixture)

pytestmark = [pytest.mark.integration, pytest.mark.soak]


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def test_memory_growth_per_process_over_a_long_run(cluster_factory):  # noqa: F811
    minutes = float(os.environ.get("DAEDALUS_SOAK_MINUTES", "30"))
    c = cluster_factory(robots=20, scenario="field", max_ticks=10**9, extra_world=[
        "--learner", "receive", "--mutation", "heterogeneous", "--extended",
        "--steps", "10000000"])
    c.start_agents(range(20))
    wait_until(lambda: c.ticks() >= 200, 120, "warm-up")
    pids = {"world": c.world.pid, **{f"agent {k}": p.pid for k, p in c.procs.items()}}
    start = {name: _rss_mb(pid) for name, pid in pids.items()}
    try:  # the soak's length is a timeout on the world's exit: it must not exit
        c.world.wait(timeout=minutes * 60)
        pytest.fail("the world died during the soak")
    except subprocess.TimeoutExpired:
        pass
    end = {name: _rss_mb(pid) for name, pid in pids.items()}
    growth = {name: end[name] - start[name] for name in pids}
    print(f"\nafter {minutes:g} min and {c.ticks()} ticks, RSS growth (MB): " +
          ", ".join(f"{k} {v:+.1f}" for k, v in growth.items()))
    worst = max(growth.values())
    assert worst < 50.0, f"a process grew {worst:.1f} MB"
