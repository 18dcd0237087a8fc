"""A run started by hand explains itself: the world says how many agents it still waits
for and how to start with fewer, and ends, saying so, once every agent has left."""

from __future__ import annotations

import json
import signal
import subprocess
import sys

import pytest

from tests.integration.harness import free_port, port_open, stop_all, wait_until
from tests.integration.test_security import ROOT

pytestmark = pytest.mark.integration


def _daedalus(*args):
    return subprocess.Popen([sys.executable, "-m", "daedalus", *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_a_world_says_whom_it_waits_for_and_ends_when_its_agents_are_gone(tmp_path):
    port = free_port()
    run_dir = tmp_path / "run"
    world = _daedalus("world", "--scenario", "field", "--robots", "2", "--run", "byhand",
                      "--listen", f"tcp/127.0.0.1:{port}", "--run-dir", str(run_dir),
                      "--join-timeout", "8", "--abandoned-after", "3", "--rate", "50",
                      "--json")
    procs = [world]
    try:
        wait_until(lambda: port_open(port) or world.poll() is not None, 60, "the router")
        launch = _daedalus("launch", "--agents", "0", "--credentials",
                           str(run_dir / "credentials"))
        procs.append(launch)
        log = run_dir / "world.log"  # the world's own log, written as it goes

        def started() -> bool:  # one agent of two: the world waits, says so, starts with it
            return log.exists() and "starting with them" in log.read_text()

        wait_until(started, 60, "the world starting with the agents that came")
        launch.send_signal(signal.SIGTERM)  # the launcher stopped on purpose
        launch.communicate(timeout=30)
        out, err = world.communicate(timeout=90)
        assert "waiting for agents: 1 of 2 joined" in err, err[-3000:]
        assert "--agents N" in err and "--robots N" in err
        assert "agent 0 left (its process was stopped)" in err, err[-3000:]
        assert "died" not in err, err[-3000:]  # stopped on purpose: not a death
        assert "every agent has left" in err, err[-3000:]
        assert "ending the run" in err
        summary = json.loads(out)
        assert world.returncode == 0 and summary["joins"] == 1, summary
        assert summary["deaths"] == 0, summary
        text = log.read_text()  # the world's log, in its run directory
        assert "waiting for agents: 1 of 2 joined" in text and "agent 0 left" in text
        assert 0 < summary["world_ticks"] < 2000, summary  # ended early, not at the end
    finally:
        stop_all(procs)


def test_a_world_no_agent_joins_ends_saying_how_to_start_them(tmp_path):
    port = free_port()
    world = _daedalus("world", "--scenario", "field", "--robots", "3", "--run", "alone",
                      "--listen", f"tcp/127.0.0.1:{port}", "--run-dir", str(tmp_path / "r"),
                      "--join-timeout", "2", "--json")
    try:
        out, err = world.communicate(timeout=90)
        assert "no agent joined within 2 s: ending the run" in err, err[-2000:]
        assert "daedalus launch --agents 0-2" in err
        assert json.loads(out)["world_ticks"] == 0
    finally:
        stop_all([world])
