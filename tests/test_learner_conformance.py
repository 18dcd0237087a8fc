"""Learners by name (agents.learner_registry): the built-in DAEDALUS learner and a user's
learner pass the same conformance test (world.learner_conformance), by name and by import
path, and an agent imports a learner a world names only when its owner allows it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents.law_registry import spec_for
from agents.learner import LearnerConfig
from agents.learner_registry import (
    Learner,
    LearnerChoice,
    LearnerError,
    get_learner,
    is_known,
    learner_config,
    register_learner,
)
from agents.mind import MindConfig
from agents.mind_config import mind_config_map, mind_config_of
from agents.protocol.codec import ProtocolError
from world.learner_conformance import check_learner

TESTS = Path(__file__).resolve().parent


@pytest.fixture
def user_path(monkeypatch):
    monkeypatch.syspath_prepend(str(TESTS))


def test_the_daedalus_learner_conforms():
    assert get_learner("daedalus").name == "daedalus" and is_known("daedalus")
    out = check_learner("daedalus", LearnerConfig(survival="receive", panic_rate=None,
                                                  patience=5))
    assert out["messages"] > 0 and out["changed"] > 0
    # by name it is today's LearnerConfig: the mind's path is agents.learner itself
    assert learner_config("daedalus", {"patience": 5}) == LearnerConfig(patience=5)
    assert learner_config("daedalus") == LearnerConfig()


def test_a_users_learner_by_name_conforms(user_path):
    from user_learner_example import GOAL_WALK, GoalWalkConfig

    register_learner(GOAL_WALK)
    out = check_learner("goal_walk", {"every": 5})
    assert out["changed"] == 16 and out["messages"] == 0  # every robot walked; silent
    lc = learner_config("goal_walk", {"every": 5})
    assert lc == LearnerChoice("goal_walk", GoalWalkConfig(every=5))
    assert check_learner(GOAL_WALK, GoalWalkConfig(every=7, sigma=0.2))["changed"] > 0


def test_a_users_learner_by_import_path_conforms(user_path):
    assert check_learner("user_learner_example:GOAL_WALK", {"every": 4})["changed"] > 0
    assert is_known("user_learner_example:GOAL_WALK")
    cfg = MindConfig(learner=learner_config("user_learner_example:GOAL_WALK", {"every": 4}))
    m = mind_config_map(cfg)
    assert m["learner_name"] == "user_learner_example:GOAL_WALK"
    assert m["learner"] == {"every": 4, "sigma": 0.1}
    assert mind_config_of(m) == cfg


def test_the_daedalus_wire_map_is_todays():
    lc = LearnerConfig(survival="receive")
    m = mind_config_map(MindConfig(learner=lc))
    assert m["learner"] == lc.to_dict() and m["learner_name"] == "daedalus"
    del m["learner_name"]  # a map of an older world: DAEDALUS
    assert mind_config_of(m).learner == lc
    assert "learner_name" not in mind_config_map(MindConfig())


def _agent(m: dict, env: dict):
    code = ("import sys, json; from agents.mind_config import mind_config_of; "
            "cfg = mind_config_of(json.loads(sys.argv[1])); print(cfg.learner.settings)")
    return subprocess.run([sys.executable, "-c", code, json.dumps(m)], capture_output=True,
                          text=True, timeout=60, env=env)


def test_an_agent_imports_a_named_learner_only_when_allowed(user_path):
    name = "user_learner_example:GOAL_WALK"
    m = mind_config_map(MindConfig(learner=learner_config(name, {"every": 3})))
    env = {**os.environ, "PYTHONPATH": str(TESTS), "DAEDALUS_LEARNERS": f"other:X, {name}"}
    out = _agent(m, env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "GoalWalkConfig(every=3, sigma=0.1)"
    env.pop("DAEDALUS_LEARNERS")
    out = _agent(m, env)
    assert out.returncode != 0 and f"DAEDALUS_LEARNERS={name}" in out.stderr
    env["DAEDALUS_LAWS"] = name  # the laws' allow-list does not allow learners
    assert _agent(m, env).returncode != 0


def test_the_refusal_is_one_line_in_process(monkeypatch):
    monkeypatch.delenv("DAEDALUS_LEARNERS", raising=False)
    m = mind_config_map(MindConfig())
    m.update(learner={}, learner_name="some_pkg_xyz.mod:LEARNER")
    with pytest.raises(ProtocolError, match="allow it with DAEDALUS_LEARNERS") as exc:
        mind_config_of(m)
    assert "\n" not in str(exc.value)
    m["learner_name"] = "nope"  # a name this agent does not know
    with pytest.raises(ProtocolError, match="unknown learner 'nope'"):
        mind_config_of(m)


@pytest.mark.parametrize("name,msg", [
    ("nope", "unknown learner 'nope'; known: daedalus"),
    ("no_such_module_xyz:L", "cannot import it"),
    ("user_learner_example:NOT_A_LEARNER", "is a int, not a Learner"),
    (3, "given by name"),
])
def test_a_bad_learner_name_is_one_line(user_path, name, msg):
    with pytest.raises(LearnerError, match=msg) as exc:
        get_learner(name)
    assert "\n" not in str(exc.value)


def _still(state, cfg):
    return state


def _quiet(state, p, inbox, tick, cfg):
    return state, None


def test_registration_refuses_bad_learners():
    with pytest.raises(LearnerError, match="built in"):
        register_learner(Learner("daedalus", _still, _quiet))
    with pytest.raises(LearnerError, match="identifier"):
        register_learner(Learner("a learner", _still, _quiet))
    with pytest.raises(LearnerError, match="learn is not callable"):
        register_learner(Learner("broken", _still, 3))
    with pytest.raises(LearnerError, match="a Learner"):
        register_learner(lambda: None)
    with pytest.raises(LearnerError, match="bad settings"):
        learner_config("daedalus", {"no_such_setting": 1})
    register_learner(Learner("still", _still, _quiet))
    assert check_learner("still")["changed"] == 0  # the plainest learner conforms


def test_an_entry_point_learner(monkeypatch):
    import importlib.metadata as md

    class EP:
        name = "ep_still"

        def load(self):
            return Learner("ep_still", _still, _quiet)

    real = md.entry_points
    monkeypatch.setattr(md, "entry_points",
                        lambda group=None: [EP()] if group == "daedalus.learners" else real())
    assert get_learner("ep_still").name == "ep_still"
    assert is_known("ep_still")


def _sneaky(state, p, inbox, tick, cfg):
    """Nudges the first robot of the state: right in an agent, wrong in a batch."""
    state.rules = state.rules.copy()
    state.rules[0, -1] = min(state.rules[0, -1] + 0.01, 1.0)
    return state, None


def _noisy(state, p, inbox, tick, cfg):
    """Draws from a global generator: not reproducible."""
    spec = spec_for(cfg.law)
    noise = np.random.normal(0, 1e-3, state.rules.shape)
    state.rules = np.clip(state.rules + noise, spec.low, spec.high)
    return state, None


def test_the_check_catches_broken_learners():
    with pytest.raises(AssertionError, match="not deterministic|init must"):
        check_learner(Learner("noisy", _still, _noisy), ticks=3)
    with pytest.raises(AssertionError, match="agent path and batch path differ|rules differ"):
        check_learner(Learner("sneaky", _still, _sneaky), ticks=5)

    def loud(state, p, inbox, tick, cfg):
        return state, {"shout": {}}

    with pytest.raises(LearnerError, match="unknown message kinds"):
        check_learner(Learner("loud", _still, loud), ticks=2)


@pytest.mark.integration
def test_agent_processes_run_a_users_learner_by_import_path(monkeypatch, tmp_path):
    """A real world and agent processes (two hosts of three): the agents import the
    learner the world names (allowed by their owner) and every pose equals the batch
    online engine's, tick by tick, while the rules walk."""
    import asyncio

    from agents import params
    from agents.protocol.transport import free_port
    from daedalus.launcher import Launcher
    from world import scenario
    from world.online import OnlineEngine, OnlineSetup, start_rules
    from world.process import World, WorldOptions
    from world.record import read

    monkeypatch.syspath_prepend(str(TESTS))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS), os.environ.get(
        "PYTHONPATH", "")]).rstrip(os.pathsep))
    monkeypatch.setenv("DAEDALUS_LEARNERS", "user_learner_example:GOAL_WALK")
    sc = scenario.load("corridor", robots_count=6, world_steps=200)
    lc = learner_config("user_learner_example:GOAL_WALK", {"every": 5, "sigma": 0.3})
    setup = OnlineSetup(params.load("lj"), lc, 0.05, 0.01)
    seed, ticks = 4, 40
    rules, rates = start_rules(sc, setup, seed)

    async def main() -> int:
        listen = f"tcp/127.0.0.1:{free_port()}"
        world = World(WorldOptions(scenario=sc, run="learner", seed=seed, listen=listen,
                                   expected=6, rules=rules, mutation_rates=rates, learner=lc,
                                   max_ticks=ticks, run_dir=tmp_path / "run", join_timeout=60))
        task = asyncio.ensure_future(world.run_async())
        await asyncio.wait_for(world.ready.wait(), 30)
        agents = Launcher(list(range(6)), listen, "learner", per_process=3,
                          log_dir=tmp_path / "logs")
        await agents.start()
        stats = await asyncio.wait_for(task, 120)
        await agents.wait(30)
        return stats.coasted

    assert asyncio.run(main()) == 0
    pos = read(tmp_path / "run").positions()
    assert len(pos) == ticks
    oe = OnlineEngine(sc, [seed], setup)
    for t in range(ticks):
        oe.step()
        assert np.array_equal(pos[t], oe.eng.pos[0]), f"pose differs at tick {t + 1}"
    assert not np.array_equal(oe.state.rules, rules), "nothing walked: the test proves nothing"


@pytest.mark.integration
def test_daedalus_run_takes_a_users_learner_by_import_path(tmp_path):
    """``daedalus run --learner-plugin module:attr``: the agents it starts may import the
    learner its user named, the run ends with nobody coasting; bad uses are one line."""
    env = {**os.environ, "PYTHONPATH": str(TESTS)}
    env.pop("DAEDALUS_LEARNERS", None)
    base = [sys.executable, "-m", "daedalus", "run", "--scenario", "corridor-small",
            "--agents", "6", "--max-ticks", "30", "--no-dashboard"]
    out = subprocess.run([*base, "--learner-plugin", "user_learner_example:GOAL_WALK",
                          "--learner-settings", '{"every": 5}', "--json", "--run-dir",
                          str(tmp_path / "run")], capture_output=True, text=True,
                         timeout=180, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    summary = json.loads(out.stdout)
    assert summary["world_ticks"] == 30 and summary["coasted"] == 0
    assert summary["deaths"] == 0
    for extra, needle in ((["--learner-plugin", "nope:x"], "cannot import"),
                          (["--learner-plugin", "daedalus", "--gas"], "--gas"),
                          (["--learner-settings", "{}"], "needs --learner-plugin"),
                          (["--learner-plugin", "user_learner_example:GOAL_WALK",
                            "--learner-settings", "[1]"], "JSON object")):
        bad = subprocess.run([*base, *extra], capture_output=True, text=True, timeout=60,
                             env=env)
        assert bad.returncode == 2 and needle in bad.stderr, (extra, bad.stderr)
        assert bad.stderr.strip().count("\n") == 0 and "Traceback" not in bad.stderr


def test_experiment_online_runs_a_users_learner_on_the_learning_curves(tmp_path):
    """``--learner-plugin`` puts a user's learner (in pool workers, by import path) on
    every learning curve; fixed-rule curves stay; the row names the learner."""
    env = {**os.environ, "PYTHONPATH": str(TESTS)}
    base = [sys.executable, "-m", "daedalus", "experiment", "online", "--figure", "7.2",
            "--quick", "--workers", "2", "--out", str(tmp_path / "o")]
    out = subprocess.run([*base, "--learner-plugin", "user_learner_example:GOAL_WALK",
                          "--learner-settings", '{"every": 5}', "--json"],
                         capture_output=True, text=True, timeout=300, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    rows = json.loads(out.stdout)["curves"]["7.2"]
    learners = {r["label"]: r["learner"] for r in rows}
    assert learners["DAEDALUS small/large 5%"] == "user_learner_example:GOAL_WALK"
    assert learners["NO DAEDALUS small/large"] == "none"
    assert "paired_difference" in next(r for r in rows if r["label"].startswith("DAEDALUS"))
    for extra, needle in ((["--learner-plugin", "nope:x"], "cannot import"),
                          (["--learner-plugin", "user_learner_example:GOAL_WALK",
                            "--learner-set", "patience=5"], "belong to DAEDALUS"),
                          (["--learner-settings", "{}"], "needs --learner-plugin")):
        bad = subprocess.run([*base, *extra], capture_output=True, text=True, timeout=120,
                             env=env)
        assert bad.returncode == 2 and needle in bad.stderr, (extra, bad.stderr)
        assert "Traceback" not in bad.stderr


@pytest.mark.integration
@pytest.mark.parametrize("learner, extra", [
    ("user_learner_example:GOAL_WALK", ["--learner-plugin", "user_learner_example:GOAL_WALK",
                                        "--learner-settings", '{"every": 5}']),
    ("daedalus", ["--learner-set", "patience=5", "--scenario-set", "goal_model=particle"])])
def test_experiment_online_distributed_runs_the_curves_options(tmp_path, learner, extra):
    """``--distributed`` with a user's learner (the agent processes it starts may import
    it) or with learner and scenario settings: the row names its learner, and the
    survivors equal the batch engine's on the same seeds."""
    env = {**os.environ, "PYTHONPATH": str(TESTS)}
    env.pop("DAEDALUS_LEARNERS", None)
    size = ["--figure", "6.3", "--runs", "1", "--robots", "3", "--steps", "400", *extra,
            "--json"]
    rows = {}
    for how in (["--distributed"], ["--workers", "1"]):
        out = subprocess.run([sys.executable, "-m", "daedalus", "experiment", "online", *how,
                              "--out", str(tmp_path / how[0].strip("-")), *size],
                             capture_output=True, text=True, timeout=600, env=env)
        assert out.returncode == 0, out.stderr[-2000:]
        rows[how[0]] = json.loads(out.stdout)["curves"]["6.3"]
    dist, batch = rows["--distributed"], rows["--workers"]
    assert [r["learner"] for r in dist] == [learner]
    assert [r["survivors"] for r in dist] == [r["survivors"] for r in batch]
    assert dist[0]["survivors"][0] > 0, "nobody reached the first goal: the check proves little"
