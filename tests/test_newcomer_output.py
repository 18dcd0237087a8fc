"""What a newcomer sees: long commands say how far they are and print their headlines."""

from __future__ import annotations

import subprocess
import sys


def test_experiment_online_prints_survivors_and_paired_gain(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "daedalus", "experiment", "online",
                           "--figure", "7.2", "--runs", "2", "--steps", "60", "--robots", "10",
                           "--out", str(tmp_path / "out")], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "robots surviving to each goal (of 10, mean of 2 runs)" in proc.stdout
    assert "paired at goal 5: DAEDALUS small/large 5% - NO DAEDALUS small/large" in proc.stdout
    assert "chunks" in proc.stderr and "left" in proc.stderr  # progress with time left


def test_run_says_where_its_record_is_and_how_to_watch_it_before_it_ticks(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "daedalus", "run", "--agents", "3",
                           "--no-dashboard", "--max-ticks", "20", "--scenario", "field"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stderr.splitlines()
    first = next(i for i, ln in enumerate(lines) if "daedalus observe --run-dir runs/" in ln)
    ticks = [i for i, ln in enumerate(lines) if ln.startswith("tick ")]
    assert not ticks or first < ticks[0], lines
    run = lines[first].split(":")[0].removeprefix("run ")
    assert run != "default" and (tmp_path / "runs" / run).is_dir(), run  # its own name
    assert "[" not in proc.stdout and "None" not in proc.stdout, proc.stdout
