"""The README's headline commands, run for real as subprocesses: the keys and values of
their JSON, not only their exit codes. (``bench engine`` / ``bench distributed`` are
tested elsewhere.)"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

AGENTS, TICKS = 4, 30


def daedalus(*args, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    """``python -m daedalus ARGS`` in ``cwd``, in its own process group: on a timeout the
    whole group (the world and its agent processes) is stopped, then the test fails."""
    proc = subprocess.Popen([sys.executable, "-m", "daedalus", *args], cwd=cwd, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            out, err = proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate(timeout=15)
        pytest.fail(f"daedalus {' '.join(args)} timed out after {timeout} s:\n{err[-3000:]}")
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


@pytest.mark.integration
def test_run_the_main_job_with_a_few_agents(tmp_path):
    """``daedalus run``: a world, 4 agent processes, 30 ticks; the JSON summary, the run
    directory under ./runs with its config, record and summary."""
    proc = daedalus("run", "--agents", str(AGENTS), "--max-ticks", str(TICKS), "--no-dashboard",
                    "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr
    s = json.loads(proc.stdout)
    for key in ("ticks", "world_ticks", "agents", "agents_alive", "joins", "survivors",
                "damaged_survivors", "collisions", "connectivity", "reachability",
                "time_to_goal", "invalid_messages", "state", "run_dir", "record_torn",
                "mean_ticks_per_s", "wall_seconds"):
        assert key in s, key
    assert s["ticks"] == s["world_ticks"] == TICKS
    assert s["state"] == "ended" and s["stopped_by"] is None and not s["record_torn"]
    assert s["agents"] == s["joins"] == s["agents_alive"] == AGENTS
    assert s["deaths"] == 0 and s["invalid_messages"] == 0
    assert 0 <= s["collisions"] <= AGENTS
    assert 1 <= s["connectivity"] <= AGENTS
    assert 0.0 <= s["reachability"] <= 100.0
    assert len(s["survivors"]) == len(s["damaged_survivors"]) <= 5  # goals reached so far
    assert all(0 <= d <= v <= AGENTS for v, d in zip(s["survivors"], s["damaged_survivors"]))
    assert s["mean_ticks_per_s"] > 0 and s["wall_seconds"] > 0

    run_dir = tmp_path / s["run_dir"]
    assert run_dir.parent == tmp_path / "runs" and run_dir.is_dir()
    assert json.loads((run_dir / "summary.json").read_text()) == s
    config = json.loads((run_dir / "config.json").read_text())
    assert config["agents"] == AGENTS and config["scenario"]["robots"]["count"] == AGENTS
    from world.record import read

    rec = read(run_dir)
    assert rec.n == AGENTS and not rec.torn
    assert [t["tick"] for t in rec.ticks] == list(range(1, TICKS + 1))
    assert len(list((run_dir / "agents").iterdir())) == AGENTS  # one log per agent


FIGURE, RUNS, ROBOTS, STEPS = "6.3", 2, 3, 400  # seed 1: runs of 800 and 400 ticks


def _curves(out: Path, figure: str) -> list[dict]:
    return json.loads((out / "online.json").read_text())[figure]


@pytest.mark.integration
def test_experiment_online_distributed_at_a_tiny_size(tmp_path):
    """``daedalus experiment online --distributed``: 2 runs of 3 agent processes; every
    per-curve value in range and equal to the batch engine's on the same seeds."""
    size = ["--figure", FIGURE, "--runs", str(RUNS), "--robots", str(ROBOTS),
            "--steps", str(STEPS), "--json"]
    proc = daedalus("experiment", "online", "--distributed", "--out", "dist", *size,
                    cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads(proc.stdout)
    assert set(result) == {"out", "figures", "seconds", "files", "curves"}
    assert result["figures"] == [FIGURE] and result["seconds"] > 0
    assert [c["label"] for c in result["curves"][FIGURE]] == ["DAEDALUS (collisions)"]
    assert all((tmp_path / f).is_file() for f in result["files"])
    assert "distributed" in (tmp_path / "dist" / "online.md").read_text()

    curves = _curves(tmp_path / "dist", FIGURE)
    assert len(curves) == 1
    c = curves[0]
    for key in ("label", "runs", "robots", "survivors", "survivors_std", "surviving_pct",
                "colliding_pct", "by_rate", "by_group", "exchanges_per_run", "seconds"):
        assert key in c, key
    assert c["label"] == "DAEDALUS (collisions)"
    assert c["runs"] == RUNS and c["robots"] == ROBOTS
    assert len(c["survivors"]) == len(c["surviving_pct"]) == len(c["colliding_pct"]) == 5
    assert all(0 <= v <= ROBOTS for v in c["survivors"])
    assert all(a >= b for a, b in zip(c["survivors"], c["survivors"][1:]))
    assert c["survivors"][0] > 0, "nobody reached the first goal: the check proves little"
    assert c["surviving_pct"] == pytest.approx([100 * v / ROBOTS for v in c["survivors"]])
    assert all(p is None or 0 <= p <= 100 for p in c["colliding_pct"])
    assert len(c["by_rate"]) == len(c["by_group"]) == 6  # the start, then every goal
    assert sum(c["by_rate"][0]) == sum(c["by_group"][0]) == ROBOTS  # everyone starts
    assert c["exchanges_per_run"] >= 0

    batch = daedalus("experiment", "online", "--workers", "1", "--out", "batch", *size,
                     cwd=tmp_path)
    assert batch.returncode == 0, batch.stderr[-3000:]
    b = _curves(tmp_path / "batch", FIGURE)[0]
    for key in ("survivors", "colliding_pct", "by_rate", "by_group", "exchanges_per_run"):
        assert c[key] == b[key], key
