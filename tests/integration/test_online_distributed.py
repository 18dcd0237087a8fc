"""DAEDALUS over real Zenoh and real agent processes equals the batch engine's online run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents import params
from agents.learner import LearnerConfig
from observer.batch import env_seeds
from tests.integration.test_distributed import cluster_factory  # noqa: F401 (fixture)
from world import scenario
from world.online import OnlineEngine, OnlineSetup

pytestmark = pytest.mark.integration


def test_online_run_with_learning_equals_the_batch_engine(cluster_factory):  # noqa: F811
    """20 learning agents (extended heterogeneous), 300 ticks: poses, rules exchanged and
    every robot's worthiness and mutation rate as in the batch engine, exactly."""
    ticks, robots, seed = 300, 20, 5
    c = cluster_factory(robots=robots, seed=seed, max_ticks=ticks,
                        extra_world=["--learner", "receive", "--mutation", "heterogeneous",
                                     "--extended"])
    c.start_agents(range(robots))
    summary = c.wait_world(timeout=300)
    assert summary["world_ticks"] == ticks and summary["coasted"] == 0
    assert summary["invalid_messages"] == 0
    rec = c.record()
    got = rec.positions()
    sc = scenario.load("corridor", robots_count=robots)
    lc = LearnerConfig(survival="receive", panic_rate=None, extended=True)
    oe = OnlineEngine(sc, env_seeds(seed, 1), OnlineSetup(
        params.load("lj", sc.controller_rules), lc, "heterogeneous", 0.01))
    exchanged = 0
    for t in range(ticks):
        oe.step()
        assert np.array_equal(oe.eng.pos[0], got[t]), f"pose differs at tick {t + 1}"
        exchanged += len(rec.ticks[t]["exchanges"])
    last = rec.ticks[-1]
    # The record's worthiness and rates are those the agents reported with their last
    # action, i.e. the batch state after the learner step of the last tick.
    assert np.array_equal(np.frombuffer(last["w"]), oe.state.worthiness)
    assert np.array_equal(np.frombuffer(last["mu"]), oe.state.mutation_rate)
    assert exchanged == oe.exchanges, "rule messages delivered differ"
    assert oe.state.rules_version.sum() > 0, "nothing was learned: the test proves nothing"


def test_stage_closes_with_learning_equal_the_batch_engine(cluster_factory, tmp_path):  # noqa: F811
    """A short corridor (stages 500 wide, 150 steps each, 10 obstacles) with DAEDALUS:
    two stages close within 300 ticks, by their time limit, and the distributed world
    passes on exactly the robots the batch engine does (every robot that reached the
    goal at some tick of the stage), pose for pose."""
    ticks, robots, seed = 300, 20, 5
    shipped = Path(scenario.__file__).parent / "scenarios" / "corridor.toml"
    text = shipped.read_text(encoding="utf-8")
    for old, new in (("width = 1600.0", "width = 500.0"), ("steps = 2000", "steps = 150"),
                     ("count = 90", "count = 10"), ("count = 60", f"count = {robots}")):
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path = tmp_path / "short-corridor.toml"
    path.write_text(text, encoding="utf-8")
    sc = scenario.load(str(path))
    assert (sc.world_width, sc.world_steps, sc.obstacles_count) == (500.0, 150, 10)
    c = cluster_factory(robots=robots, seed=seed, max_ticks=ticks, scenario=str(path),
                        extra_world=["--learner", "receive"])
    c.start_agents(range(robots))
    summary = c.wait_world(timeout=300)
    assert summary["world_ticks"] == ticks and summary["coasted"] == 0
    rec = c.record()
    got = rec.positions()
    lc = LearnerConfig(survival="receive", panic_rate=None)
    oe = OnlineEngine(sc, env_seeds(seed, 1), OnlineSetup(
        params.load("lj", sc.controller_rules), lc, 0.05, 0.01))
    closes = []
    for t in range(ticks):
        res = oe.step()
        closes += [(t + 1, stage, surv) for _e, stage, surv, _d in res.closed]
        assert np.array_equal(oe.eng.pos[0], got[t]), f"pose differs at tick {t + 1}"
        world_closed = [(t + 1, s, v) for s, v, _d in rec.ticks[t].get("closed", [])]
        assert world_closed == [(t + 1, stage, surv) for tt, stage, surv in closes
                                if tt == t + 1]
    assert len(closes) == 2 and 0 < closes[0][2] < robots, closes
