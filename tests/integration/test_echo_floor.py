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


PARENT = """
import os, subprocess, sys, threading, zenoh
from agents.protocol.transport import AGENT_ENV, free_port
from daedalus.bench.echo_floor import _config, agent_command
endpoint = f"tcp/127.0.0.1:{free_port()}"
s = zenoh.open(_config("router", listen=endpoint))
alive = threading.Event()
s.liveliness().declare_subscriber("echo/alive/*", lambda smp: alive.set(), history=True)
p = subprocess.Popen(agent_command(0, endpoint, sys.argv[1]), env={**os.environ, **AGENT_ENV})
print(p.pid if alive.wait(60) else -1, flush=True)
threading.Event().wait(120)  # until the test kills this router
"""


@pytest.mark.parametrize("mode", ["asyncio", "callback"])
def test_an_echo_agent_ends_with_its_router(mode):
    """A router killed with SIGKILL cannot kill its echo agents: they see it gone."""
    import os
    import select
    import signal

    root = str(Path(__file__).resolve().parents[2])
    parent = subprocess.Popen([sys.executable, "-c", PARENT, mode], stdout=subprocess.PIPE,
                              text=True, env={**os.environ, "PYTHONPATH": root})
    try:
        pid = int(parent.stdout.readline() or -1)
        assert pid > 0, "the echo agent did not come up"
        exited = os.pidfd_open(pid)  # readable once the agent has exited (zombie or reaped)
        try:
            parent.send_signal(signal.SIGKILL)
            parent.wait(10)
            gone = bool(select.select([exited], [], [], 10)[0])
            if not gone:
                os.kill(pid, signal.SIGKILL)
        finally:
            os.close(exited)
        assert gone, "the echo agent outlived its router"
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait(10)
