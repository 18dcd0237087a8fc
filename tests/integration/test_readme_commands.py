"""The README's by-hand commands, run exactly as README.md prints them.

The commands are parsed out of the README's command table ("What is here"), so this
test breaks when the README changes. Only placeholders are substituted: HOST ->
127.0.0.1, the port 7447 -> a free port (7447 may be taken), K -> 0, ``...`` -> the
endpoint, RUN -> the test's run directory, ``0-59`` -> 1-3 (with agent 0 by hand, the
four robots the world is told to expect), ``pause|resume|stop|abort`` -> stop. The
world gets the options that size it for a test (four robots, a field that only time
ends, so the stop is what ends it). Every process of a test keeps its registry of live
runs in the test's own ``XDG_STATE_HOME`` ("your run" is the test's run).
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agents.protocol.transport import AGENT_ENV, free_port
from tests.integration.harness import port_open, wait_until, world_account

pytestmark = pytest.mark.integration

README = Path(__file__).resolve().parents[2] / "README.md"
WORLD_SIZE = ["--robots", "4", "--scenario", "field", "--steps", "1000000"]


def _rows() -> list[list[str]]:
    """The commands of each row of the README's table (first column)."""
    text = README.read_text()
    section = text.split("## What is here", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in section.splitlines():
        if line.startswith("| `daedalus"):
            first = re.split(r"(?<!\\)\|", line)[1]
            rows.append([c.replace("\\|", "|") for c in re.findall(r"`([^`]+)`", first)])
    return rows


def readme_commands() -> dict[str, str]:
    """The by-hand commands of the README's table (its first world row), by subcommand."""
    found: dict[str, str] = {}
    for cmds in _rows():
        if any(c.startswith("daedalus world ") for c in cmds):
            for c in cmds:  # the first by-hand row: world, agent, launch
                found.setdefault(c.split()[1], c)
        elif cmds[0].split()[:2] in (["daedalus", "observe"], ["daedalus", "command"]):
            found[cmds[0].split()[1]] = cmds[0]
    assert set(found) == {"world", "agent", "launch", "observe", "command"}, found
    return found


def thousand_robot_commands() -> list[str]:
    """The README's row with the swarm world and a launch of hosts."""
    (row,) = [r for r in _rows() if any("--scenario swarm" in c for c in r)]
    return row


def argv(cmd: str, port: int, run_dir: Path | None = None) -> list[str]:
    """A README command with its placeholders filled in, as an argv."""
    endpoint = f"tcp/127.0.0.1:{port}"
    out = []
    for tok in shlex.split(cmd):
        if tok == "RUN" or tok.startswith("RUN/"):
            assert run_dir is not None, f"{cmd!r} names a run directory"
            tok = str(run_dir) + tok[3:]
        elif tok == "...":
            tok = endpoint
        elif tok == "K":
            tok = "0"
        elif tok == "0-59":
            tok = "1-3"
        elif tok == "pause|resume|stop|abort":
            tok = "stop"
        elif tok.startswith("tcp/"):
            tok = tok.replace("HOST", "127.0.0.1").replace(":7447", f":{port}")
        assert not re.search(r"[A-Z]{2,}|[\[\]|]", tok), f"unknown placeholder in {cmd!r}"
        out.append(tok)
    assert out[0] == "daedalus"
    return daedalus() + out[1:]


def open_argv(cmd: str, port: int) -> list[str]:
    """A README agent or launch command for an open (``--insecure``) world: its
    credentials option replaced by the endpoint (an open run has no credentials)."""
    toks = argv(cmd, port, Path("/unused"))
    i = toks.index("--credentials")
    return toks[:i] + ["--connect", f"tcp/127.0.0.1:{port}"] + toks[i + 2:]


def daedalus() -> list[str]:
    """The installed ``daedalus`` entry point beside this Python (else ``-m daedalus``)."""
    exe = shutil.which("daedalus", path=str(Path(sys.executable).parent))
    return [exe] if exe else [sys.executable, "-m", "daedalus"]


class Procs:
    """Processes of one test; whatever is still running at the end is stopped."""

    def __init__(self, cwd: Path):
        self.cwd = cwd
        self.run_dir = cwd / "run"
        self.env = {**AGENT_ENV, **os.environ, "XDG_STATE_HOME": str(cwd / "state")}
        self.all: list[subprocess.Popen] = []

    def start(self, args: list[str], **kw) -> subprocess.Popen:
        p = subprocess.Popen(args, cwd=self.cwd, env=self.env, stdin=subprocess.DEVNULL,
                             stdout=kw.pop("stdout", subprocess.PIPE),
                             stderr=kw.pop("stderr", subprocess.PIPE), text=True, **kw)
        self.all.append(p)
        return p

    def close(self) -> None:
        for p in self.all:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.all:
            try:
                p.communicate(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.communicate(timeout=10)


@pytest.fixture
def procs(tmp_path):
    ps = Procs(tmp_path)
    yield ps
    ps.close()


def start_world(procs: Procs, port: int, *extra: str) -> subprocess.Popen:
    world = procs.start(argv(readme_commands()["world"], port, procs.run_dir)
                        + [*WORLD_SIZE, *extra])
    wait_until(lambda: port_open(port) or world.poll() is not None, 60, "the world's router")
    assert world.poll() is None, world.communicate(timeout=10)
    return world


def test_the_readme_by_hand_run_joins_ticks_and_stops(procs):
    port = free_port()
    cmds = readme_commands()
    world = start_world(procs, port)
    agent = procs.start(argv(cmds["agent"], port, procs.run_dir))
    launch = procs.start(argv(cmds["launch"], port, procs.run_dir))
    seen = procs.cwd / "observe.out"
    with open(seen, "w") as f:  # a file, so a bounded wait can poll what it printed
        observe = procs.start(argv(cmds["observe"], port) + ["--no-dashboard"], stdout=f,
                              stderr=subprocess.STDOUT)
    running = re.compile(r"run (\S+) tick (\d+) running .*agents live 4 ")

    def four_ticking():
        for m in running.finditer(seen.read_text()):
            if int(m.group(2)) > 10:
                return m
        assert observe.poll() is None, seen.read_text()
        return None

    m = wait_until(four_ticking, 150, "four agents ticking in the observer")
    run = m.group(1)  # by default the run directory's name: two runs never share one
    assert run == procs.run_dir.name, (run, procs.run_dir)
    stop = subprocess.run(argv(cmds["command"], port), cwd=procs.cwd, env=procs.env,
                          capture_output=True, text=True, timeout=60)
    assert stop.returncode == 0, stop.stdout + stop.stderr
    assert f"stop: run {run} is ended" in stop.stdout
    out, err = world.communicate(timeout=60)
    assert world.returncode == 0, err[-3000:]
    done = re.search(rf"run {re.escape(run)}: ended after (\d+) ticks; record in (\S+)", out)
    assert done and int(done.group(1)) > 10, out
    summary = json.loads((procs.cwd / done.group(2) / "summary.json").read_text())
    assert summary["joins"] == 4 and summary["stopped_by"] == "stop", summary
    assert summary["security"] == "usrpwd+ACL" and "credentials in" in err
    assert summary["deaths"] == 0
    for p in (agent, launch, observe):
        p.communicate(timeout=60)
        assert p.returncode == 0, (p.args, seen.read_text())
    assert "Traceback" not in err


@pytest.mark.timeout(600)
def test_the_readme_thousand_robot_commands_run_as_printed(procs):
    """The README's thousand-robot row, as printed (placeholders only), plus the
    world's --max-ticks so that the run ends: every robot joins, every tick answered."""
    port = free_port()
    world_cmd, launch_cmd = thousand_robot_commands()
    # --deadline: on this 2-core machine a tick of a thousand robots takes ~0.4 s; under a
    # loaded CI it was seen to pass the default 2 s, and coasting is then the machine's
    # speed, not a lost message. A lost answer still coasts, after 10 s.
    world = procs.start(argv(world_cmd, port, procs.run_dir)
                        + ["--max-ticks", "30", "--json", "--deadline", "10"])
    wait_until(lambda: port_open(port) or world.poll() is not None, 60, "the world's router")
    launch = procs.start(argv(launch_cmd, port, procs.run_dir))
    out, err = world.communicate(timeout=400)
    assert world.returncode == 0, err[-3000:]
    summary = json.loads(out)
    assert summary["joins"] == 1000 and summary["world_ticks"] == 30, summary
    assert summary["coasted"] == 0 and summary["invalid_messages"] == 0, (
        summary, world_account(procs.run_dir, err))
    lout, lerr = launch.communicate(timeout=120)
    assert launch.returncode == 0, lerr[-3000:]
    assert "started 1000 agents in 10 processes" in lerr


def test_an_agent_of_another_run_fails_in_bounded_time_naming_the_run_there(procs):
    port = free_port()
    cmds = readme_commands()
    start_world(procs, port, "--run", "elsewhere", "--insecure")
    t0 = time.monotonic()
    agent = subprocess.run(open_argv(cmds["agent"], port) + ["--run", "mine"], cwd=procs.cwd,
                           env=procs.env, capture_output=True, text=True, timeout=90)
    took = time.monotonic() - t0
    assert agent.returncode == 2, agent.stderr
    lines = agent.stderr.strip().splitlines()
    assert len(lines) == 1 and "'elsewhere'" in lines[0] and "'mine'" in lines[0], lines
    assert 14.0 < took < 60.0, f"the default bound is 15 s; took {took:.1f} s"

    launch = subprocess.run(open_argv(cmds["launch"], port) + ["--run", "mine",
                                                               "--join-timeout", "3"],
                            cwd=procs.cwd, env=procs.env, capture_output=True, text=True,
                            timeout=90)
    assert launch.returncode == 1, launch.stderr
    for k in (1, 2, 3):
        assert re.search(rf"agent {k} exited with 2: no world of run 'mine' .*'elsewhere'",
                         launch.stderr), launch.stderr


def test_without_run_an_agent_refuses_to_guess_between_two_worlds(procs):
    """One router, two worlds: an agent or a launch without --run names both, exit 2."""
    import zenoh

    from agents.discovery import live_runs
    from agents.protocol.transport import zenoh_config

    port = free_port()
    cmds = readme_commands()
    start_world(procs, port, "--run", "one", "--insecure")
    procs.start([*daedalus(), "world", "--connect", f"tcp/127.0.0.1:{port}", "--run", "two",
                 *WORLD_SIZE])
    with zenoh.open(zenoh_config("client", connect=[f"tcp/127.0.0.1:{port}"])) as s:
        wait_until(lambda: live_runs(s) == ["one", "two"], 60, "two worlds", poll=0.2)
    for name in ("agent", "launch"):
        p = subprocess.run(open_argv(cmds[name], port), cwd=procs.cwd, env=procs.env,
                           capture_output=True, text=True, timeout=60)
        assert p.returncode == 2, p.stderr
        assert p.stderr.strip().splitlines() == [
            f"daedalus {name}: error: several worlds on tcp/127.0.0.1:{port} ('one', 'two'): "
            "pick one with --run"], p.stderr
