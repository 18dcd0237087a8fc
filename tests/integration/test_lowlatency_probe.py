"""The low-latency transport probe runs, and Zenoh's default transport, the one the
project uses, delivers every message it puts."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration
SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "zenoh_lowlatency_probe.py"


def test_the_default_transport_delivers_every_burst():
    out = subprocess.run([sys.executable, str(SCRIPT), "--rounds", "1", "--json"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert set(result) == {"universal", "lowlatency"}
    for direction in result["universal"].values():
        for counts in direction.values():
            assert counts["arrived"] == counts["put"] == 1


def test_the_probe_rejects_no_rounds():
    out = subprocess.run([sys.executable, str(SCRIPT), "--rounds", "0"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "at least 1" in out.stderr
