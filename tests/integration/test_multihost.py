"""A distributed run across three "hosts": Linux network namespaces on one switched LAN.

Topology (built by ``tests/integration/netns.py``; needs root and ``ip netns``, else
every test here is skipped with the reason)::

    host A  netns dmh-a  10.77.0.1   daedalus world --listen tls/10.77.0.1:7447
    host B  netns dmh-b  10.77.0.2   daedalus launch --credentials B --agents 0-..
    host C  netns dmh-c  10.77.0.3   daedalus launch --credentials C --agents ..
            each host: loopback + eth0, a veth to its port on bridge br0 in netns dmh-sw

The world's router listens only on A's address, so every agent of B and C reaches it
over its veth and the bridge, never over loopback: real TLS over real TCP between
network stacks. The run is secured as by default (usrpwd + ACL + TLS with a run-local
CA); each agent host gets only its own robots' credentials (``daedalus credentials
export``).

- ``test_three_hosts_run_equals_the_batch_engine``: 60 agents (30 on B, 30 on C) for
  150 ticks give exactly the batch engine's poses and metrics for the same seed.
- ``test_cutting_a_hosts_link_mid_run``: the world in lockstep with a 0.5 s deadline,
  10 agents on B and 10 on C; C's cable is pulled mid-run until the world has recorded
  the death of every agent of C (each one's 2 s Zenoh lease expired). C's robots coast
  meanwhile; every agent of C, its world having gone silent, reconnects and rejoins;
  the open-ended run is then stopped with every robot of C joined again. What was cut,
  when the world noticed and what was recovered is printed (``pytest -s``).

Every process of a host is stopped at the end and the namespaces are deleted, even
after a failure; the teardown checks that no process of these runs is left.

Run with ``pytest -m multihost`` (as root); they are also part of the default run.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from agents.protocol.transport import AGENT_ENV
from tests.integration import netns
from tests.integration.harness import read_record, recorded_ticks, wait_until

pytestmark = [pytest.mark.multihost, pytest.mark.integration]

REPO = Path(__file__).resolve().parents[2]
PORT = 7447
JOINED = 32  # tick frame flags: the robot's agent is joined


@pytest.fixture
def lan():
    """Hosts a, b, c on one bridge; everything inside them stopped and removed after."""
    netns.skip_unless_available()
    net = netns.Network(["a", "b", "c"])
    with net:
        yield net
    endpoint = f"tls/{net['a'].ip}:{PORT}"
    left = _ours(endpoint)
    for pid in left:  # only processes of this test's runs, found by their endpoint
        try:
            os.kill(pid, 9)
        except ProcessLookupError:
            pass
    assert not left, f"processes left running after the test: {left}"


def _ours(endpoint: str) -> list[int]:
    """Pids of daedalus processes (world, launchers, agents) of this test's endpoint."""
    p = subprocess.run(["pgrep", "-f", f"daedalus .*{endpoint}"], capture_output=True,
                       text=True, timeout=10)
    return [int(x) for x in p.stdout.split()]


class Run:
    """A world on host A and one launcher per agent host, with their logs."""

    def __init__(self, net: netns.Network, tmp: Path, run: str):
        self.net = net
        self.run = run
        self.endpoint = f"tls/{net['a'].ip}:{PORT}"
        self.tmp = tmp
        self.run_dir = tmp / "run"
        self.logs = tmp / "logs"
        self.logs.mkdir(exist_ok=True)
        self.env = {**AGENT_ENV, **os.environ}
        self.launchers: dict[str, subprocess.Popen] = {}
        self.world: subprocess.Popen | None = None

    def start_world(self, *, robots: int, seed: int, ticks: int, extra: list[str]) -> None:
        cmd = [sys.executable, "-m", "daedalus", "world", "--listen", self.endpoint,
               "--scenario", "corridor", "--robots", str(robots), "--seed", str(seed),
               "--max-ticks", str(ticks), "--run-dir", str(self.run_dir), "--run", self.run,
               "--json", "--log-level", "WARNING", "--learner", "none", *extra]
        with open(self.logs / "world.log", "wb") as err:
            self.world = self.net["a"].popen(cmd, stdout=subprocess.PIPE, stderr=err,
                                             env=self.env, cwd=REPO)
        # the router is up when host B can open a TCP connection to it across the bridge
        wait_until(lambda: self.world.poll() is not None
                   or self.net["b"].tcp_open(self.net["a"].ip, PORT), 90,
                   "the world's router on host A, reached from host B", poll=0.3)
        assert self.world.poll() is None, self.log("world")

    def export(self, host: str, ids: str) -> Path:
        """The credentials host ``host`` gets: its own robots' logins and the run's CA."""
        out = self.tmp / f"credentials-{host}"
        p = subprocess.run([sys.executable, "-m", "daedalus", "credentials", "export",
                            str(self.run_dir), "--agents", ids, "--out", str(out)],
                           capture_output=True, text=True, timeout=60, cwd=REPO)
        assert p.returncode == 0, p.stderr
        return out

    def launch(self, host: str, ids: str, credentials: Path | None = None) -> None:
        creds = credentials or self.export(host, ids)
        cmd = [sys.executable, "-m", "daedalus", "launch", "--credentials", str(creds),
               "--agents", ids, "--log-dir", str(self.logs / f"agents-{host}")]
        with open(self.logs / f"launch-{host}.log", "wb") as err:
            self.launchers[host] = self.net[host].popen(cmd, stdout=subprocess.DEVNULL,
                                                        stderr=err, env=self.env, cwd=REPO)

    def log(self, name: str) -> str:
        path = self.logs / f"{name}.log"
        return path.read_text(errors="replace")[-4000:] if path.exists() else ""

    def record(self):
        return read_record(self.run_dir)

    def ticks(self) -> int:
        return recorded_ticks(self.run_dir)

    def events(self, kind: str) -> list[dict]:
        rec = self.record()
        return [e for e in rec.events if e["kind"] == kind] if rec is not None else []

    def wait_world(self, timeout: float) -> dict:
        """Wait for the world to finish (failing early if a launcher fails); its summary."""
        def done():
            for host, p in self.launchers.items():
                code = p.poll()
                assert code in (None, 0), f"launcher on {host} exited {code}: " + self.log(
                    f"launch-{host}")
            return self.world.poll() is not None

        wait_until(done, timeout, "the end of the run", poll=0.2)
        out = self.world.stdout.read()
        assert self.world.returncode == 0, self.log("world")
        return json.loads(out)

    def wait_launchers(self, timeout: float) -> None:
        """Every launcher exits 0 on its own once the run has ended (its agents did), and
        nothing is left running on any host before the teardown stops anything."""
        for host, p in self.launchers.items():
            try:
                code = p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                pytest.fail(f"launcher on {host} still running {timeout:.0f} s after the end")
            assert code == 0, f"launcher on {host} exited {code}: " + self.log(f"launch-{host}")
        wait_until(lambda: not self.net.pids(), 30, "every process on the hosts to exit")


def _flags(frame) -> np.ndarray:
    return np.frombuffer(frame["flags"], np.uint8)


def test_three_hosts_run_equals_the_batch_engine(lan, tmp_path):
    """World on A, 30 agents on B, 30 on C, over TLS with each host's exported
    credentials: 150 ticks equal to the batch engine's."""
    from agents import params
    from observer.batch import env_seeds
    from observer.metrics import Accumulator, from_record
    from world import scenario
    from world.engine import BatchEngine

    robots, seed, ticks = 60, 7, 150
    r = Run(lan, tmp_path, "mh-equal")
    t0 = time.monotonic()
    # a generous deadline: under load no agent may coast (that would change the run)
    r.start_world(robots=robots, seed=seed, ticks=ticks,
                  extra=["--deadline", "30", "--join-timeout", "400"])
    r.launch("b", "0-29")
    r.launch("c", "30-59")
    wait_until(lambda: len(r.events("join")) >= robots, 400, "60 agents to join", poll=0.5)
    joined_at = time.monotonic()
    # every agent joined from its own host: its pid lives in that host's namespace
    pids = {h: set(lan[h].pids()) for h in ("b", "c")}
    for e in r.events("join"):
        host = "b" if e["id"] < 30 else "c"
        assert e["pid"] in pids[host], f"agent {e['id']} (pid {e['pid']}) is not on host {host}"
    summary = r.wait_world(timeout=400)
    r.wait_launchers(timeout=60)
    print(f"\n3 hosts, {robots} agents: joined in {joined_at - t0:.1f} s, {ticks} ticks in "
          f"{time.monotonic() - joined_at:.1f} s ({summary['mean_ticks_per_s']} ticks/s)")
    assert summary["world_ticks"] == ticks and summary["state"] == "ended"
    assert summary["security"] == "usrpwd+ACL+TLS"
    assert summary["coasted"] == 0 and summary["deaths"] == 0
    assert summary["invalid_messages"] == 0 and summary["agents_alive"] == robots
    rec = r.record()
    assert rec.end is not None and not rec.torn
    got = rec.positions()
    assert got.shape == (ticks, robots, 2)
    sc = scenario.load("corridor", robots_count=robots)
    eng = BatchEngine(sc, env_seeds(seed, 1), params.load("lj", sc.controller_rules))
    assert np.array_equal(eng.obstacles[0], np.frombuffer(rec.header["obstacles"]).reshape(-1, 2))
    acc = Accumulator(1, robots)
    for t in range(ticks):
        res = eng.step()
        assert np.array_equal(eng.pos[0], got[t]), f"pose differs at tick {t + 1}"
        acc.update(res.tick, res.lcc, res.at_goal, res.inside, np.array([True]), res.closed)
    assert acc.results()[0].summary() == from_record(rec).summary()


@pytest.mark.chaos
@pytest.mark.timeout(900)  # above the sum of its bounded waits, so theirs is the message
def test_cutting_a_hosts_link_mid_run(lan, tmp_path):
    """Pull host C's cable mid-run: C's robots coast, die at the lease, rejoin.

    Event by event, never by the clock: the cable stays out until the world has recorded
    the death of every agent of C (however long the leases take on a loaded machine), is
    put back, and the open-ended run (no stage time-out, no tick limit in reach) is stopped
    once every agent of C has died, rejoined and is joined again in a recorded frame."""
    robots = 20
    on_b, on_c = list(range(10)), list(range(10, 20))
    r = Run(lan, tmp_path, "mh-cut")
    r.start_world(robots=robots, seed=11, ticks=1_000_000,
                  extra=["--deadline", "0.5", "--join-timeout", "300", "--steps", "1000000"])
    r.launch("b", "0-9")
    r.launch("c", "10-19")
    wait_until(lambda: r.ticks() >= 50, 300, "50 ticks before the cut", poll=0.2)

    lan["c"].link_down()
    cut_wall, cut_tick = time.time(), r.ticks()
    try:
        # every agent of C, not the first: each session has its own lease, and one put
        # back before its lease ran out survives the cut, never dies and never rejoins
        wait_until(lambda: {e["id"] for e in r.events("death")} >= set(on_c), 120,
                   "the world to record the death of every agent of C", poll=0.2)
    finally:
        lan["c"].link_up()
    up_wall, up_tick = time.time(), r.ticks()
    dead_in_cut = sorted({e["id"] for e in r.events("death")})

    def recovered():
        rec = r.record()
        if rec is None or not rec.ticks:
            return False
        assert rec.end is None, "the open-ended run ended on its own"
        died = {e["id"]: e["tick"] for e in rec.events if e["kind"] == "death"}
        back = {e["id"] for e in rec.events if e["kind"] == "rejoin"
                and e["id"] in died and e["tick"] >= died[e["id"]]}
        return back >= set(on_c) and bool((_flags(rec.ticks[-1])[on_c] & JOINED).all())

    wait_until(recovered, 300, "every agent of C to die, rejoin and be joined again", poll=0.2)
    back_wall, back_tick = time.time(), r.ticks()
    wait_until(lambda: r.ticks() >= back_tick + 20, 120, "20 ticks with C back", poll=0.2)
    assert r.world.poll() is None, r.log("world")
    r.world.send_signal(signal.SIGTERM)  # the end of the open-ended run: state "ended"
    summary = r.wait_world(timeout=300)
    r.wait_launchers(timeout=60)

    rec = r.record()
    deaths = [e for e in rec.events if e["kind"] == "death"]
    rejoins = [e for e in rec.events if e["kind"] == "rejoin"]
    print(f"\ncut: host C ({lan['c'].ip}, agents {on_c[0]}-{on_c[-1]}) off the switch at tick "
          f"{cut_tick} for {up_wall - cut_wall:.1f} s (link back at tick {up_tick}); "
          f"dead on record while cut: {dead_in_cut}")
    for e in deaths:
        print(f"  world noticed: agent {e['id']} dead at tick {e['tick']}, "
              f"{e['detected'] - cut_wall:.2f} s after the cut")
    for e in rejoins:
        print(f"  recovered: agent {e['id']} rejoined at tick {e['tick']}, "
              f"{e['wall'] - up_wall:.2f} s after the link came back")
    print(f"  all of C joined again by tick {back_tick} ({back_wall - up_wall:.1f} s after); "
          f"run {rec.end['state']} after {summary['world_ticks']} ticks; "
          f"coasted actions {summary['coasted']}, deaths {summary['deaths']}, "
          f"rejoins {summary['rejoins']}")

    assert summary["state"] == "ended" and summary["world_ticks"] > back_tick
    assert rec.end is not None and rec.end["state"] == "ended" and not rec.torn
    assert [t["tick"] for t in rec.ticks] == list(range(1, summary["world_ticks"] + 1))
    last = _flags(rec.ticks[-1])
    assert (last[on_c] & JOINED).all(), f"agents of C not joined at the end: {last[on_c]}"
    assert (last[on_b] & JOINED).all(), "an agent of B was lost though its link never went"
    assert summary["agents_alive"] == robots
    assert summary["coasted"] > 0, "nothing coasted: the cut had no effect"
    assert sorted(e["id"] for e in deaths) == on_c, "every agent of C dies once, none of B"
    assert all(e["tick"] >= cut_tick for e in deaths), "a death on record before the cut"
    for e in deaths:  # every death was followed by that agent's rejoin
        assert any(j["id"] == e["id"] and j["tick"] >= e["tick"] for j in rejoins), e


@pytest.mark.slow  # a benchmark run (the namespace hosts themselves: the tests above)
@pytest.mark.timeout(900)
def test_bench_scale_across_namespace_hosts():
    """``daedalus bench scale --netns``: the 1,000-robot world on host A, its robots in
    ten host processes on B and C, every tick answered by every robot."""
    netns.skip_unless_available()
    out = subprocess.run([sys.executable, "-m", "daedalus", "bench", "scale", "--netns",
                          "--robots", "1000", "--per-process", "100", "--ticks", "20",
                          "--json"], capture_output=True, text=True, timeout=800)
    assert out.returncode == 0, out.stderr[-2000:]
    row = json.loads(out.stdout)["runs"][0]
    assert row["robots"] == 1000 and row["processes"] == 10 and row["ticks_done"] == 20
    assert row["complete_ticks"] == 20 and row["coasted_actions"] == 0
    assert row["ticks_per_s"] > 0 and row["latency_ms"]["50"] > 0
    assert "agents on dmh-b and dmh-c" in out.stderr
    left = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    assert netns.PREFIX not in left, "namespaces left behind"


def test_a_host_with_the_wrong_credentials_is_refused_in_one_line(lan, tmp_path):
    """Host C holds the credentials of another run (same robots, same endpoint): its
    launch is refused at the first login, with one line, exit 2, and starts no agent;
    host B, with the run's own, joins."""
    from daedalus.security import credentials as cr

    r = Run(lan, tmp_path, "mh-wrong")
    r.start_world(robots=2, seed=3, ticks=1_000_000, extra=["--steps", "1000000"])
    other = cr.create(tmp_path / "other-run", "mh-wrong", range(2), listen=r.endpoint)
    wrong = tmp_path / "credentials-c"
    cr.export(other, wrong, agents=[1])
    p = lan["c"].popen([sys.executable, "-m", "daedalus", "launch", "--credentials", str(wrong),
                        "--agents", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       env=r.env, cwd=REPO, text=True)
    out, err = p.communicate(timeout=120)
    lines = [x for x in err.splitlines() if x.strip()]
    assert p.returncode == 2 and len(lines) == 1, err
    assert "refused" in lines[0] and "agent-1" in lines[0] and "/root/.cargo" not in lines[0]
    assert r.events("join") == []
    r.launch("b", "0")
    wait_until(lambda: len(r.events("join")) == 1, 120, "host B's agent to join", poll=0.3)
    r.world.send_signal(signal.SIGTERM)
    r.wait_world(timeout=120)
    r.wait_launchers(timeout=60)
