"""Real processes on loopback for the integration tests: a world, agents, waits with
timeouts (never bare sleeps), and cleanup that leaves nothing running."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from agents.protocol.transport import AGENT_ENV, free_port
from world.record import RecordError, read


def stop_all(procs, grace: float = 10.0) -> None:
    """SIGTERM every process still running, then wait (SIGKILL after ``grace`` s);
    collects their output so no pipe is left open."""
    procs = [p for p in procs if p is not None]
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in procs:
        try:
            p.communicate(timeout=grace)
        except subprocess.TimeoutExpired:
            p.kill()
            p.communicate(timeout=10)
        except ValueError:  # its pipes were already read and closed
            p.wait(timeout=grace)


def wait_until(predicate, timeout: float, what: str, poll: float = 0.05):
    """Poll ``predicate`` until it returns a truthy value; fail after ``timeout`` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(poll)  # polling interval of a bounded wait, not synchronization
    raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")


def read_record(run_dir: Path):
    """The run's record so far, or None while the world has not written one."""
    try:
        return read(run_dir)
    except (RecordError, OSError):
        return None


def world_account(run_dir: Path, stderr: str) -> str:
    """What a failed run's world said: the invalid messages by reason from its record's
    end line, and its log without the join lines (for an assertion's message)."""
    rec = read_record(run_dir)
    invalid = rec.end.get("invalid") if rec is not None and rec.end else None
    said = [ln for ln in stderr.splitlines() if ln.strip() and " joined (pid " not in ln]
    return f"invalid by reason: {invalid}; the world's log:\n" + "\n".join(said[-60:])


def recorded_ticks(run_dir: Path) -> int:
    rec = read_record(run_dir)
    return len(rec.ticks) if rec is not None else 0


def port_open(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


class Cluster:
    """A world process and agent processes for one test."""

    def __init__(self, tmp: Path, *, robots: int, scenario: str = "corridor", seed: int = 3,
                 max_ticks: int = 200, extra_world: list[str] | None = None,
                 hosts: tuple[str, ...] = ()):
        """``hosts``: robot ranges that will run as hosts (``start_host``): each gets its
        login in the run's credentials (``daedalus world --host-group``)."""
        self.secure = "--insecure" not in (extra_world or [])
        extra_world = [*(extra_world or []), *(a for h in hosts for a in ("--host-group", h))]
        if "--learner" not in extra_world:  # the batch engine these runs are compared with
            extra_world += ["--learner", "none"]
        self.port = free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self.run_dir = tmp / "run"
        self.run = "t"
        self.robots = robots
        self.procs: dict[int, subprocess.Popen] = {}
        self.logs = tmp / "logs"
        self.logs.mkdir(exist_ok=True)
        self.env = {**AGENT_ENV, **os.environ}
        cmd = [sys.executable, "-m", "daedalus", "world", "--scenario", scenario,
               "--robots", str(robots), "--seed", str(seed), "--run", self.run,
               "--listen", self.endpoint, "--run-dir", str(self.run_dir), "--max-ticks",
               str(max_ticks), "--json", "--log-level", "WARNING", *(extra_world or [])]
        self.world = subprocess.Popen(cmd, stdout=subprocess.PIPE,
                                      stderr=open(self.logs / "world.log", "wb"), env=self.env)
        wait_until(lambda: port_open(self.port) or self.world.poll() is not None, 60, "the router")
        assert self.world.poll() is None, (self.logs / "world.log").read_text()

    @property
    def login(self) -> list[str]:
        """The options a client of this (secured by default) run logs in with."""
        return ["--credentials", str(self.run_dir / "credentials")] if self.secure else []

    def start_agent(self, k: int, *extra: str) -> subprocess.Popen:
        cmd = [sys.executable, "-m", "daedalus", "agent", "--id", str(k), "--connect",
               self.endpoint, "--run", self.run, "--log-level", "INFO", *self.login, *extra]
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL,
                             stderr=open(self.logs / f"agent-{k}.log", "ab"), env=self.env)
        self.procs[k] = p
        return p

    def start_host(self, ids: str, *extra: str) -> subprocess.Popen:
        """Robots ``ids`` (e.g. ``"0-8"``) in one process (``daedalus agent --ids``),
        keyed in ``procs`` by the first id."""
        first = int(ids.split("-")[0].split(",")[0])
        cmd = [sys.executable, "-m", "daedalus", "agent", "--ids", ids, "--connect",
               self.endpoint, "--run", self.run, "--log-level", "INFO", *self.login, *extra]
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL,
                             stderr=open(self.logs / f"host-{first}.log", "ab"), env=self.env)
        self.procs[first] = p
        return p

    def start_agents(self, ids) -> None:
        for k in ids:
            self.start_agent(k)

    def record(self):
        return read_record(self.run_dir)

    def ticks(self) -> int:
        return recorded_ticks(self.run_dir)

    def events(self, kind: str) -> list[dict]:
        """The recorded events of ``kind`` so far (none while there is no record)."""
        rec = self.record()
        return [e for e in rec.events if e["kind"] == kind] if rec is not None else []

    def wait_world(self, timeout: float) -> dict:
        import json

        out, _ = self.world.communicate(timeout=timeout)
        assert self.world.returncode == 0, (self.logs / "world.log").read_text()[-3000:]
        return json.loads(out)

    def stop_world(self, timeout: float) -> dict:
        """End an open-ended run now (SIGTERM: the world ends it cleanly, state "ended",
        and tells its agents); the world's summary."""
        assert self.world.poll() is None, "the world ended on its own before it was stopped"
        self.world.send_signal(signal.SIGTERM)
        return self.wait_world(timeout)

    def close(self) -> None:
        stop_all([*self.procs.values(), self.world])
