"""The observer over real Zenoh: read-only, killable, and the operator's commands."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys

import pytest

from tests.integration.harness import wait_until
from tests.integration.test_distributed import cluster_factory  # noqa: F401 (fixture)

pytestmark = pytest.mark.integration


def _daedalus(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "daedalus", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def test_observer_killed_and_restarted_while_the_run_completes(cluster_factory):  # noqa: F811
    c = cluster_factory(robots=6, max_ticks=1500)
    c.start_agents(range(6))
    wait_until(lambda: c.ticks() >= 20, 120, "20 ticks")
    first = _daedalus("observe", "--connect", c.endpoint, "--run", c.run, "--no-dashboard")
    line = first.stdout.readline()  # blocks until the observer prints (it has a timeout)
    assert f"run {c.run}" in line, line + first.stderr.read()
    first.send_signal(signal.SIGKILL)
    first.wait(timeout=10)
    second = _daedalus("observe", "--connect", c.endpoint, "--run", c.run, "--no-dashboard",
                       "--json")
    summary = c.wait_world(timeout=240)
    out, err = second.communicate(timeout=60)
    assert second.returncode == 0, err
    assert summary["world_ticks"] == 1500 and summary["coasted"] == 0
    rec = c.record()
    assert rec.end is not None and len(rec.ticks) == 1500 and not rec.torn
    last = json.loads(out[out.index("{"):])
    assert last["state"] in ("ended", "aborted") and last["frames"] > 0
    assert "tick" in out


def test_operator_pause_resume_abort_reach_world_and_agents(cluster_factory):  # noqa: F811
    # a field that cannot end by itself before the abort: four robots are done with the
    # corridor in about 4,300 ticks (seed 3), a few seconds, less than three commands can
    # take on a loaded machine (CI once saw "ended" instead of "aborted")
    c = cluster_factory(robots=4, max_ticks=100000, scenario="field",
                        extra_world=["--steps", "1000000"])
    c.start_agents(range(4))
    wait_until(lambda: c.ticks() >= 10, 120, "10 ticks")
    for verb in ("pause", "resume"):
        p = _daedalus("command", verb, "--connect", c.endpoint, "--run", c.run, "--json",
                      "--reason", f"test {verb}")
        out, err = p.communicate(timeout=60)
        assert p.returncode == 0, out + err
        assert json.loads(out)["confirmed"]
    p = _daedalus("command", "abort", "--connect", c.endpoint, "--run", c.run, "--json")
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0 and json.loads(out)["state"] == "aborted", out + err
    c.world.wait(timeout=60)
    for a in c.procs.values():
        assert a.wait(timeout=30) == 0
    rec = c.record()
    verbs = [e["verb"] for e in rec.events if e["kind"] == "command"]
    assert verbs == ["pause", "resume", "abort"]
    assert rec.end["state"] == "aborted"


def test_command_without_a_world_is_a_clear_error():
    from agents.protocol.transport import free_port

    p = _daedalus("command", "pause", "--connect", f"tcp/127.0.0.1:{free_port()}",
                  "--timeout", "2")
    out, err = p.communicate(timeout=60)
    assert p.returncode != 0 and "Traceback" not in err


@pytest.mark.skipif(shutil.which("tmux") is None, reason="tmux not installed")
def test_dashboard_renders_in_a_real_terminal(cluster_factory, tmp_path):  # noqa: F811
    c = cluster_factory(robots=8, max_ticks=100000)
    c.start_agents(range(8))
    wait_until(lambda: c.ticks() >= 5, 120, "5 ticks")
    session = f"daedalus-test-{os.getpid()}"
    cmd = (f"{sys.executable} -m daedalus observe --connect {c.endpoint} --run {c.run} "
           f"--duration 60 2> {tmp_path / 'observe.err'}")
    # the terminal's own size, not the test runner's (pytest-xdist sets COLUMNS=80)
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}
    subprocess.run(["tmux", "new-session", "-d", "-s", session, "-x", "160", "-y", "50", cmd],
                   check=True, env={**env, "TERM": "xterm-256color"})
    try:
        def screen():
            out = subprocess.run(["tmux", "capture-pane", "-p", "-t", session],
                                 capture_output=True, text=True).stdout
            return out if "worthiness" in out and "tick" in out else None

        text = wait_until(screen, 60, "the dashboard on screen", poll=0.3)
        assert any(0x2800 <= ord(ch) <= 0x28FF for ch in text), "no braille minimap"
        subprocess.run(["tmux", "send-keys", "-t", session, "2"], check=True)  # sort by worthiness
        subprocess.run(["tmux", "send-keys", "-t", session, "q"], check=True)
        wait_until(lambda: subprocess.run(["tmux", "has-session", "-t", session],
                                          capture_output=True).returncode != 0, 30, "quit")
    finally:
        subprocess.run(["tmux", "kill-session", "-t", session], capture_output=True)
    assert c.world.poll() is None, "the observer disturbed the world"
