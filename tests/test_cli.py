"""The ``daedalus`` command line: JSON keys, bad arguments."""

from __future__ import annotations

import json
import subprocess
import sys


def daedalus(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "daedalus", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_batch_json_has_the_four_metrics():
    proc = daedalus("batch", "--runs", "3", "--steps", "300", "--seed", "2", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    for key in ("collisions", "connectivity", "reachability", "time_to_goal", "runs"):
        assert key in out
    assert out["runs"] == 3
    assert 0.0 <= out["reachability"] <= 100.0


def test_bad_arguments_exit_2_without_traceback():
    for args in (["batch", "--runs", "0"], ["batch", "--law", "gravity"],
                 ["batch", "--scenario", "nowhere"], ["batch", "--rules", "/no/such.json"]):
        proc = daedalus(*args)
        assert proc.returncode == 2, (args, proc.stderr)
        assert "Traceback" not in proc.stderr
