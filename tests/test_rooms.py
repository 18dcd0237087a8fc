"""The rooms world end to end: batch metrics, the rooms experiment, its errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np


def run(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "daedalus", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_batch_on_rooms_prints_the_usual_metrics():
    proc = run("batch", "--scenario", "rooms", "--runs", "4", "--steps", "400", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    text = json.dumps(out)
    for key in ("collisions", "connectivity", "reachability"):
        assert key in text


def test_experiment_rooms_reports_every_curve_with_standard_errors(tmp_path):
    proc = run("experiment", "rooms", "--quick", "--runs", "3", "--json", "--out",
               str(tmp_path / "r"))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    labels = [c["label"] for c in out["curves"]]
    assert labels == ["offline rules", "DAEDALUS", "DAEDALUS + gas"]
    for c in out["curves"]:
        assert c["runs"] == 3 and "se" in c and len(c["survivors_runs"]) == 3
        assert len(c["rooms_entered"]) == 10
        assert c["rooms_entered"][0] == 60.0  # everyone starts in room 0
        assert 0 <= c["survivors"] <= 60
    for c in out["curves"][1:]:
        d = np.array(c["survivors_runs"]) - np.array(out["curves"][0]["survivors_runs"])
        assert c["paired_difference"] == d.mean()
    for c in out["curves"]:  # every room change is by a door or through a wall
        assert c["door_crossings"] >= 0 and c["wall_crossings"] >= 0
    assert (tmp_path / "r" / "rooms.md").read_text().count("| DAEDALUS") == 6  # 3 tables


def test_experiment_rooms_needs_walls_and_says_so_in_one_line():
    proc = run("experiment", "rooms", "--quick", "--scenario", "field")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "[walls]" in proc.stderr and proc.stderr.strip().count("\n") == 0
