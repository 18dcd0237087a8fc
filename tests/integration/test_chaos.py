"""Chaos over real processes and real Zenoh: kill -9 agents and the world mid-run.

Each test prints what was killed, when it was detected and what was recovered
(run with ``pytest -m chaos -s`` to read it).
"""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time

import msgpack
import numpy as np
import pytest

from tests.integration.harness import Cluster, wait_until
from tests.integration.test_distributed import cluster_factory  # noqa: F401 (fixture)

pytestmark = [pytest.mark.integration, pytest.mark.chaos]
LEARN = ["--learner", "receive", "--mutation", "heterogeneous", "--extended"]


def _events(c, kind):
    rec = c.record()
    return [e for e in (rec.events if rec else []) if e["kind"] == kind]


def _checkpoint(path):
    """An agent's checkpoint (written atomically), or None while it has written none."""
    try:
        return msgpack.unpackb(path.read_bytes(), raw=False)
    except FileNotFoundError:
        return None


def test_kill_20_percent_of_agents_restart_half_from_their_checkpoints(cluster_factory,  # noqa: F811
                                                                       tmp_path):
    """Kill -9 four of twenty learning agents; restart two from their checkpoints. A
    restarted agent is killed only once its checkpoint holds a rules version that moved
    (> 0), or "it went on from its checkpoint" could not be told from "it started over":
    each of the two is drawn, at its kill, among the agents whose checkpoint already
    does (waiting for one agent in particular to mutate could take minutes). The run
    is open-ended and stopped once both are back in recorded frames."""
    n = 20
    c = cluster_factory(robots=n, max_ticks=100000, extra_world=LEARN)
    ckpt = {k: tmp_path / f"agent-{k}.ckpt" for k in range(n)}
    for k in range(n):
        c.start_agent(k, "--checkpoint", str(ckpt[k]))
    rng = random.Random(7)
    kinds = rng.sample(["restart", "restart", "kill", "kill"], 4)
    kill_at = sorted(rng.sample(range(120, 400), len(kinds)))
    alive = set(range(n))

    def moved() -> list[int]:
        return sorted(k for k in alive
                      if (_checkpoint(ckpt[k]) or {}).get("rules_version", 0) > 0)

    killed, restart = {}, []
    for kind, at in zip(kinds, kill_at):
        wait_until(lambda at=at: c.ticks() >= at, 300, f"tick {at}")
        if kind == "restart":
            wait_until(moved, 300, "a checkpoint holding a rules version > 0")
            k = rng.choice(moved())
            restart.append(k)
        else:
            k = rng.choice(sorted(alive))
        alive.discard(k)
        c.procs[k].send_signal(signal.SIGKILL)
        c.procs[k].wait(timeout=30)
        killed[k] = c.ticks()
    victims = sorted(killed)
    wait_until(lambda: {e["id"] for e in _events(c, "death")} >= set(victims), 120,
               "all deaths on record")
    saved = {}
    for k in restart:
        saved[k] = _checkpoint(ckpt[k])  # what the restarted process will offer
        assert saved[k]["rules_version"] > 0, (k, saved[k])
        c.start_agent(k, "--checkpoint", str(ckpt[k]))

    def back() -> bool:
        got = {e["id"]: e["tick"] for e in _events(c, "rejoin")}
        return set(saved) <= set(got) and c.ticks() >= max(got.values()) + 2

    wait_until(back, 300, f"agents {sorted(saved)} to rejoin and tick on", poll=0.2)
    summary = c.stop_world(timeout=120)
    rec = c.record()
    deaths = {e["id"]: e for e in _events(c, "death")}
    rejoins = {e["id"]: e for e in _events(c, "rejoin")}
    print(f"\nkilled {sorted(killed)} at ticks {[killed[k] for k in sorted(killed)]}; "
          f"deaths recorded at ticks {[deaths[k]['tick'] for k in sorted(deaths)]}; "
          f"restarted {sorted(saved)} (rules versions "
          f"{[saved[k]['rules_version'] for k in sorted(saved)]}): rejoined at ticks "
          f"{[rejoins[k]['tick'] for k in sorted(rejoins)]}, "
          f"resumed={[rejoins[k]['resumed'] for k in sorted(rejoins)]}")
    assert set(deaths) == set(victims)
    assert set(rejoins) == set(saved) and all(e["resumed"] for e in rejoins.values())
    assert summary["state"] == "ended" and rec.end is not None and not rec.torn
    assert [t["tick"] for t in rec.ticks] == list(range(1, summary["world_ticks"] + 1))
    # Nothing lost: each restarted agent goes on from its checkpoint, not from scratch.
    for k, raw in saved.items():
        t = rejoins[k]["tick"]
        frame = next(f for f in rec.ticks if f["tick"] == t + 1)
        rv = np.frombuffer(frame["rv"], "<i4")[k]
        mu = np.frombuffer(frame["mu"], "<f8")[k]
        assert rv >= raw["rules_version"] > 0, f"agent {k} lost its rules version"
        assert mu in (raw["mutation_rate"],) or rv > raw["rules_version"]
    flags = np.frombuffer(rec.ticks[-1]["flags"], np.uint8)
    alive = (flags & 32).astype(bool)
    assert alive.sum() == n - len(victims) + len(saved)


def test_kill_a_host_of_eight_robots_and_restart_it_from_their_checkpoints(
        cluster_factory, tmp_path):  # noqa: F811
    """Kill -9 the process of robots 0-7 (a host, ``--ids``) of a learning run with two
    more hosts: all eight die together and no other; the host restarted with the same
    checkpoint directory brings each robot back with its own state (resumed), and the
    others never missed a beat."""
    n = 24
    c = cluster_factory(robots=n, max_ticks=100000, extra_world=LEARN,
                        hosts=("0-7", "8-15", "16-23"))
    ckpt = tmp_path / "ckpt"
    for ids in ("0-7", "8-15", "16-23"):
        c.start_host(ids, "--checkpoint-dir", str(ckpt))
    victims = list(range(8))
    wait_until(lambda: all((_checkpoint(ckpt / f"agent-{k}.ckpt") or {}).get("tick", 0) > 0
                           for k in victims), 300, "every victim's checkpoint")
    killed_at = c.ticks()
    c.procs[0].send_signal(signal.SIGKILL)
    c.procs[0].wait(timeout=30)
    wait_until(lambda: {e["id"] for e in _events(c, "death")} >= set(victims), 120,
               "the eight deaths on record")
    saved = {k: _checkpoint(ckpt / f"agent-{k}.ckpt") for k in victims}
    c.start_host("0-7", "--checkpoint-dir", str(ckpt))

    def back() -> bool:
        got = {e["id"]: e["tick"] for e in _events(c, "rejoin")}
        return set(victims) <= set(got) and c.ticks() >= max(got.values()) + 2

    wait_until(back, 300, "robots 0-7 to rejoin and tick on", poll=0.2)
    summary = c.stop_world(timeout=120)
    rec = c.record()
    deaths = {e["id"] for e in _events(c, "death")}
    rejoins = {e["id"]: e for e in _events(c, "rejoin")}
    print(f"\nkilled host 0-7 at tick {killed_at}; deaths {sorted(deaths)}; rejoined at "
          f"{sorted({e['tick'] for e in rejoins.values()})}")
    assert deaths == set(victims), "exactly the host's robots die"
    assert set(rejoins) == set(victims) and all(e["resumed"] for e in rejoins.values())
    assert summary["state"] == "ended" and rec.end is not None and not rec.torn
    for k in victims:  # each robot's own state came back, not a copy of another's
        frame = next(f for f in rec.ticks if f["tick"] == rejoins[k]["tick"] + 1)
        assert np.frombuffer(frame["rv"], "<i4")[k] >= saved[k]["rules_version"]
    alive = (np.frombuffer(rec.ticks[-1]["flags"], np.uint8) & 32).astype(bool)
    assert alive.all()


KILLS = 5


@pytest.mark.parametrize("learning", [False, True], ids=["plain", "learning"])
def test_a_world_killed_five_times_resumes_into_the_uninterrupted_run(tmp_path, learning):
    """kill -9 the world five times mid-run and resume it each time (``daedalus world
    --resume``, same endpoint, agents never restarted): every agent is back within
    seconds each time, and the run equals the same seed's uninterrupted run beside it:
    every pose of every tick, every metric, the survivors per stage, the tick count (and
    with learning every robot's rules version, worthiness and mutation rate)."""
    n, ticks = 10, 1200
    # Checkpoints every 0.2 s (not the default 1 s): each kill waits for one 80 ticks past
    # the last resume, and a fast run would otherwise move on by a second of ticks more
    # each time, past the end of the run before the fifth kill.
    # A long deadline: the two runs must not coast a tick (they would differ by it), and
    # a loaded machine (the other test process) can hold an agent past the default 2 s.
    extra = (LEARN if learning else []) + ["--checkpoint-every", "0.2", "--deadline", "30"]
    (tmp_path / "ref").mkdir()
    (tmp_path / "cut").mkdir()
    ref = Cluster(tmp_path / "ref", robots=n, max_ticks=ticks, extra_world=extra)
    cut = Cluster(tmp_path / "cut", robots=n, max_ticks=ticks, extra_world=extra)
    try:
        ref.start_agents(range(n))
        cut.start_agents(range(n))
        back_in, resumed_at = [], []
        for i in range(KILLS):
            floor = resumed_at[-1] if resumed_at else 0
            wait_until(lambda f=floor: _checkpoint_tick(cut) >= f + 80, 180,
                       f"a checkpoint 80 ticks past tick {floor}")
            cut.world.send_signal(signal.SIGKILL)
            cut.world.wait(timeout=10)
            t0 = time.monotonic()
            cut.world = subprocess.Popen(
                [sys.executable, "-m", "daedalus", "world", "--resume", str(cut.run_dir),
                 "--listen", cut.endpoint, "--json", "--log-level", "INFO"],
                stdout=subprocess.PIPE, env=cut.env,
                stderr=open(cut.logs / f"world-resumed-{i}.log", "wb"))
            wait_until(lambda i=i: len(cut.events("rejoin")) >= n * (i + 1), 60,
                       f"all {n} agents back after resume {i + 1}", poll=0.1)
            back_in.append(round(time.monotonic() - t0, 1))
            resumed_at.append(cut.events("resume")[-1]["from_tick"])
        got, want = cut.wait_world(timeout=300), ref.wait_world(timeout=300)
        print(f"\nresumed at ticks {resumed_at}; all {n} agents back within {back_in} s; "
              f"ended at tick {got['world_ticks']} (uninterrupted {want['world_ticks']})")
        assert max(back_in) < 20, f"agents took {back_in} s to return"
        for key in ("world_ticks", "ticks", "collisions", "connectivity", "reachability",
                    "time_to_goal", "survivors", "damaged_survivors", "coasted", "state"):
            assert got[key] == want[key], (key, got[key], want[key])
        assert got["rejoins"] == n * KILLS and got["coasted"] == 0
        a, b = cut.record(), ref.record()
        assert [t["tick"] for t in a.ticks] == list(range(1, ticks + 1))
        assert np.array_equal(a.positions(), b.positions())
        for fa, fb in zip(a.ticks, b.ticks):
            for key in ("stage", "rv", "w", "mu", "flags", "closed"):
                assert fa[key] == fb[key], (fa["tick"], key)
        for p in [*cut.procs.values(), *ref.procs.values()]:
            assert p.wait(timeout=30) == 0
    finally:
        cut.close()
        ref.close()


def _checkpoint_tick(c) -> int:
    from world.checkpoint import CheckpointError, load

    try:
        return int(load(c.run_dir)["tick"])
    except CheckpointError:
        return -1
