"""Integration over real Zenoh on loopback with real agent processes."""

from __future__ import annotations

import signal

import numpy as np
import pytest

from agents import params
from observer.batch import env_seeds
from tests.integration.harness import Cluster, wait_until
from world import scenario
from world.engine import BatchEngine

pytestmark = pytest.mark.integration
JOINED = 32  # tick frame flags: the robot's agent is joined


def _flags(frame) -> np.ndarray:
    return np.frombuffer(frame["flags"], np.uint8)


@pytest.fixture
def cluster_factory(tmp_path):
    made = []

    def make(**kw):
        c = Cluster(tmp_path, **kw)
        made.append(c)
        return c

    yield make
    for c in made:
        c.close()


def test_distributed_run_equals_the_batch_engine(cluster_factory):
    """20 agent processes, 220 ticks: every pose equal to the batch engine's, exactly;
    half of them answer every tick with the compiled tick, half in Python."""
    c = cluster_factory(robots=20, seed=3, max_ticks=220)
    for k in range(20):
        c.start_agent(k, "--tick-kernel", "compiled" if k < 10 else "python")
    _equals_the_batch_engine(c, 220, 20, 3)
    for k, p in c.procs.items():
        assert p.wait(timeout=20) == 0
        said = (c.logs / f"agent-{k}.log").read_text()
        compiled = 220 if k < 10 else 0
        assert f"220 ticks answered, {compiled} of them by the compiled tick" in said, said


def test_hosts_and_both_tick_threads_equal_the_batch_engine(cluster_factory):
    """The same world with robots 0-8 and 9-17 in two hosts (one process each, tick
    bundles), 18 ticking on its callback thread and 19 on its asyncio loop: every pose
    equal to the batch engine's, exactly: which process runs a robot changes nothing."""
    c = cluster_factory(robots=20, seed=3, max_ticks=220, hosts=("0-8", "9-17"))
    c.start_host("0-8")
    c.start_host("9-17", "--tick-thread", "asyncio")
    c.start_agent(18, "--tick-thread", "callback")
    c.start_agent(19, "--tick-thread", "asyncio")
    _equals_the_batch_engine(c, 220, 20, 3)
    for p in c.procs.values():  # the run's end ends every host and agent cleanly
        assert p.wait(timeout=20) == 0


def test_a_walled_world_equals_the_batch_engine(cluster_factory):
    """The rooms world (40 walls, occlusion) with 12 agent processes: walls are sensed,
    hit and block sight in the world process exactly as in the batch engine."""
    c = cluster_factory(robots=12, seed=5, max_ticks=150, scenario="rooms")
    c.start_agents(range(12))
    _equals_the_batch_engine(c, 150, 12, 5, "rooms")
    walls = np.frombuffer(c.record().header["walls"]).reshape(-1, 4)
    assert walls.shape == (40, 4)


def _equals_the_batch_engine(c, ticks: int, robots: int, seed: int,
                             name: str = "corridor") -> None:
    summary = c.wait_world(timeout=240)
    assert summary["world_ticks"] == ticks and summary["coasted"] == 0
    assert summary["invalid_messages"] == 0
    rec = c.record()
    assert rec.end is not None and not rec.torn
    got = rec.positions()
    sc = scenario.load(name, robots_count=robots)
    eng = BatchEngine(sc, env_seeds(seed, 1), params.load("lj", sc.controller_rules),
                      mode="kernel")
    assert np.array_equal(eng.obstacles[0], np.frombuffer(rec.header["obstacles"]).reshape(-1, 2))
    for t in range(ticks):
        eng.step()
        assert np.array_equal(eng.pos[0], got[t]), f"pose differs at tick {t + 1}"
    # the metrics of the run equal the batch metrics of the same steps
    from observer.metrics import Accumulator, from_record

    eng2 = BatchEngine(sc, env_seeds(seed, 1), params.load("lj", sc.controller_rules))
    acc = Accumulator(1, robots)
    for _ in range(ticks):
        res = eng2.step()
        acc.update(res.tick, res.lcc, res.at_goal, res.inside, np.array([True]), res.closed)
    batch, live = acc.results()[0], from_record(rec)
    assert batch.summary() == live.summary()


def test_agents_exit_when_the_run_ends_and_nothing_is_left(cluster_factory):
    c = cluster_factory(robots=4, max_ticks=30)
    c.start_agents(range(4))
    c.wait_world(timeout=120)
    for p in c.procs.values():
        assert p.wait(timeout=30) == 0


def test_agent_exits_cleanly_on_sigterm(cluster_factory):
    c = cluster_factory(robots=2, max_ticks=100000)
    a = c.start_agent(0)
    c.start_agent(1)
    wait_until(lambda: c.ticks() > 5, 60, "ticks")
    a.send_signal(signal.SIGTERM)
    assert a.wait(timeout=15) == 0


def test_a_refused_id_exits_1(cluster_factory):
    c = cluster_factory(robots=2, max_ticks=100000)
    c.start_agent(0)
    c.start_agent(1)
    wait_until(lambda: c.ticks() > 2, 60, "ticks")
    intruder = c.start_agent(1)
    assert intruder.wait(timeout=30) == 1
    assert "taken" in (c.logs / "agent-1.log").read_text()


@pytest.mark.chaos
def test_sigkill_three_of_twenty_are_detected_and_one_rejoins(cluster_factory):
    """Kill -9 three of twenty agents: the world records each death (no latency bound:
    how fast is a benchmark's question) and a new process takes robot 11 back. The run
    is open-ended and stopped once robot 11 is back in a recorded frame, so a slow
    restart cannot lose a race with the end of the run."""
    c = cluster_factory(robots=20, max_ticks=100000)
    c.start_agents(range(20))
    wait_until(lambda: c.ticks() >= 60, 300, "60 ticks")
    victims = [3, 11, 17]
    before = {}
    for k in victims:
        before[k] = c.ticks()  # tick frames on record before the kill
        c.procs[k].send_signal(signal.SIGKILL)
        c.procs[k].wait(timeout=30)
    wait_until(lambda: {e["id"] for e in c.events("death")} >= set(victims), 120,
               "the three deaths on record")
    c.start_agent(11)  # a new process takes robot 11 back

    def back() -> bool:
        rec = c.record()
        ids = [e for e in (rec.events if rec else []) if e["kind"] == "rejoin" and e["id"] == 11]
        return bool(ids) and any(t["tick"] > ids[0]["tick"] and _flags(t)[11] & JOINED
                                 for t in rec.ticks[-5:])

    wait_until(back, 300, "robot 11 joined again in a recorded frame", poll=0.2)
    assert c.world.poll() is None, "the run ended on its own"
    summary = c.stop_world(timeout=120)
    rec = c.record()
    deaths = {e["id"]: e for e in rec.events if e["kind"] == "death"}
    assert set(deaths) == set(victims)
    for k in victims:  # seen after the kill, never before it
        assert deaths[k]["tick"] >= before[k], (k, deaths[k], before[k])
    rejoins = [e for e in rec.events if e["kind"] == "rejoin"]
    assert [e["id"] for e in rejoins] == [11]
    assert summary["state"] == "ended" and rec.end["state"] == "ended" and not rec.torn
    ticks = summary["world_ticks"]
    assert [t["tick"] for t in rec.ticks] == list(range(1, ticks + 1))
    # the dead bodies stayed in the world as inert robots: still recorded every tick
    assert rec.positions().shape == (ticks, 20, 2)
    alive = (_flags(rec.ticks[-1]) & JOINED).astype(bool)
    assert alive[11] and not alive[3] and not alive[17]
    assert alive.sum() == 18, "an agent that was not killed left the run"
    for p in c.procs.values():  # every agent still running exits cleanly at the end
        if p.returncode is None:
            assert p.wait(timeout=60) == 0


def test_a_maxelbot_on_the_emulator_takes_the_place_of_a_simulated_agent(cluster_factory):
    """Kill simulated agent 3 mid-run; a Maxelbot body on the board emulator (real pty,
    real pyserial) joins as robot 3; the world takes its pose from the body's reports
    and the run completes."""
    from firmware_bridge.emulator import Emulator

    c = cluster_factory(robots=6, max_ticks=700)
    c.start_agents(range(6))
    wait_until(lambda: c.ticks() >= 40, 120, "40 ticks")
    c.procs[3].send_signal(signal.SIGKILL)
    c.procs[3].wait(timeout=10)
    wait_until(lambda: any(e["kind"] == "death" for e in (c.record().events if c.record() else [])),
               30, "the death of agent 3")
    with Emulator(pose=(0.0, 0.0, 0.0), realtime=True) as emu:
        path = emu.start()
        hw = c.start_agent(3, "--body", "maxelbot", "--port", f"pty:{path}")
        summary = c.wait_world(timeout=240)
        assert hw.wait(timeout=30) == 0
        final = np.array(emu.pose[:2])
    assert summary["world_ticks"] == 700 and summary["invalid_messages"] == 0
    rec = c.record()
    rejoin = [e for e in rec.events if e["kind"] == "rejoin" and e["id"] == 3]
    assert rejoin and rejoin[0]["body"] == "maxelbot"
    pos = rec.positions()
    t0 = rejoin[0]["tick"]
    anchor = pos[t0 - 1, 3]
    moved = pos[-1, 3] - anchor
    assert np.linalg.norm(final) > 1.0, "the emulated robot never moved"
    assert np.linalg.norm(moved - final) < 10.0, (moved, final)


def test_real_time_ticks_on_the_period_and_records_who_answered(cluster_factory):
    """``--rate 20``: the world never ticks faster than the rate (the next tick starts on
    the period's boundary even when every action is in early), and each recorded tick
    says which robots' actions arrived in time (flag 64)."""
    c = cluster_factory(robots=4, scenario="field", max_ticks=40, extra_world=["--rate", "20"])
    c.start_agents(range(4))
    summary = c.wait_world(timeout=120)
    assert summary["world_ticks"] == 40
    assert summary["mean_ticks_per_s"] <= 20 * 1.02, summary  # never early (a bound, not a timing)
    rec = c.record()
    answered = np.array([(_flags(t) & 64) > 0 for t in rec.ticks])
    joined = np.array([(_flags(t) & JOINED) > 0 for t in rec.ticks])
    assert not (answered & ~joined).any(), "an action counted for a robot not joined"
    coasted = int((joined & ~answered).sum())
    assert coasted == summary["coasted"] and summary["complete_ticks"] == int(
        (answered == joined).all(axis=1).sum()), summary
