"""The echo-floor benchmark runs: real router, real agent processes, both modes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration
SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "zenoh_echo_floor.py"


@pytest.mark.parametrize("mode", ["asyncio", "callback"])
def test_echo_floor_runs_and_leaves_nothing(mode):
    out = subprocess.run([sys.executable, str(SCRIPT), "--agents", "3", "--ticks", "50",
                          "--mode", mode], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert f"{mode} echo, 3 agents:" in out.stdout and "ticks/s" in out.stdout
    left = subprocess.run(["pgrep", "-f", "daedalus.bench.echo_floor --agent"],
                          capture_output=True)
    assert left.stdout.strip() == b""


def test_echo_floor_rejects_bad_counts():
    out = subprocess.run([sys.executable, str(SCRIPT), "--agents", "0"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 2 and "at least 1" in out.stderr
