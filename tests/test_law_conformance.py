"""Force laws by name (agents.law_registry): the built-ins and users' laws pass the same
conformance test (world.law_conformance), and a user's law reaches scenarios, parameter
sets, the batch engine and agent processes by its name."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents import params
from agents.law_registry import ForceLaw, LawError, get_law, law_key, register_law, spec_for
from agents.mind_config import mind_config_map, mind_config_of
from observer.batch import run_batch
from world import scenario
from world.engine import BatchEngine, mind_config
from world.law_conformance import check_law

TESTS = Path(__file__).resolve().parent


def soft(genome, base, r, desired):
    """A test's own law: ``k (D / r - 1)`` clamped to fmax (repulsive inside D)."""
    k, fmax = genome[..., base], genome[..., base + 1]
    return np.clip(k * (desired / r - 1.0), -fmax, fmax)


SOFT = ForceLaw("soft", (("k", 0.1, 10.0), ("fmax", 1.0, 5.0)), soft,
                default_rules=np.array([2.0, 3.0, 5.0, 5.0, 2.0, 1.0, 0.2]))


@pytest.fixture
def user_path(monkeypatch):
    monkeypatch.syspath_prepend(str(TESTS))


@pytest.mark.parametrize("name", ["lj", "newtonian"])
def test_builtin_laws_conform(name):
    law = get_law(name)
    assert law.kernel is not None and law.spec is spec_for(name)
    assert check_law(law)["moved"] > 0


def test_a_users_law_conforms():
    law = register_law(SOFT)
    assert law.id >= 2 and law.kernel is None and law.spec.size == 7
    assert law.spec.names[:2] == ("k_r", "fmax_r") and law.spec.names[-1] == "fr"
    assert register_law(SOFT).id == law.id  # the same name keeps its id
    assert check_law(law)["moved"] > 0


def test_a_users_law_by_import_path_conforms(user_path):
    law = get_law("user_law_example:CUBIC")
    assert law.name == "cubic" and law_key(law.id) == "user_law_example:CUBIC"
    assert check_law(law)["moved"] > 0


def test_a_scenario_file_names_a_users_law_by_import_path(user_path, tmp_path):
    path = tmp_path / "cubic.toml"
    path.write_text('[robots]\ncount = 6\n[obstacles]\ncount = 5\n[world]\nsteps = 30\n'
                    '[controller]\nlaw = "user_law_example:CUBIC"\n')
    sc = scenario.load(str(path))
    assert sc.controller_law == "user_law_example:CUBIC"
    assert sc.to_dict()["controller"]["law"] == "user_law_example:CUBIC"  # the name is kept
    rules = params.load(sc.controller_law, sc.controller_rules)
    assert rules.shape == (7,)
    eng = BatchEngine(sc, [1, 2], rules)
    assert eng.mode == "reference"
    start = eng.pos.copy()
    for _ in range(10):
        eng.step()
    assert np.linalg.norm(eng.pos - start, axis=-1).min() > 0  # every robot moved
    runs = run_batch(sc, rules, runs=2, seed=4)
    assert len(runs) == 2 and runs[0].at_goal_series.shape[0] == 30


def test_the_agent_process_resolves_the_law_by_its_name(user_path):
    sc = scenario.load("field", controller_law="user_law_example:CUBIC")
    m = mind_config_map(mind_config(sc))
    assert m["law_name"] == "user_law_example:CUBIC"
    assert mind_config_of(m).law == get_law("user_law_example:CUBIC").id
    # a fresh process (an agent's) knows nothing but the map: it imports the law by path
    code = ("import sys, json; from agents.mind_config import mind_config_of; "
            "from agents.law_registry import spec_for; "
            "cfg = mind_config_of(json.loads(sys.argv[1])); print(spec_for(cfg.law).size)")
    env = {**os.environ, "PYTHONPATH": str(TESTS), "DAEDALUS_LAWS": "user_law_example:CUBIC"}
    import json

    m["law"] = 99  # the world's id means nothing here
    out = subprocess.run([sys.executable, "-c", code, json.dumps(m)], capture_output=True,
                         text=True, timeout=60, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "7"
    # without its owner's allowing it, an agent imports nothing a world names
    env.pop("DAEDALUS_LAWS")
    out = subprocess.run([sys.executable, "-c", code, json.dumps(m)], capture_output=True,
                         text=True, timeout=60, env=env)
    assert out.returncode != 0 and "DAEDALUS_LAWS=user_law_example:CUBIC" in out.stderr


def test_a_kernel_cannot_be_forced_on_a_law_without_one():
    register_law(SOFT)
    sc = scenario.load("field", controller_law="soft", robots_count=4)
    with pytest.raises(ValueError, match="no compiled kernel"):
        BatchEngine(sc, [1], params.load("soft"), mode="kernel")
    assert BatchEngine(sc, [1], params.load("soft")).mode == "reference"
    assert BatchEngine(scenario.load("field"), [1], params.load("lj")).mode == "kernel"


@pytest.mark.parametrize("name,msg", [
    ("nope", "unknown law 'nope'"),
    ("no_such_module_xyz:LAW", "cannot import it"),
    ("user_law_example:NOT_A_LAW", "not a ForceLaw"),
])
def test_a_bad_law_in_a_scenario_is_one_line(user_path, name, msg):
    with pytest.raises(scenario.ScenarioError, match=msg) as exc:
        scenario.load("field", controller_law=name)
    assert "\n" not in str(exc.value) and "[controller] law" in str(exc.value)


def test_registration_refuses_bad_laws():
    with pytest.raises(LawError, match="built in"):
        register_law(ForceLaw("lj", (("k", 0, 1),), soft))
    with pytest.raises(LawError, match="identifier"):
        register_law(ForceLaw("a law", (("k", 0, 1),), soft))
    with pytest.raises(LawError, match="default_rules"):
        register_law(ForceLaw("short", (("k", 0, 1),), soft, default_rules=np.ones(3)))
    with pytest.raises(LawError, match="low <= high"):
        register_law(ForceLaw("upside", (("k", 1, 0),), soft))
    register_law(ForceLaw("no_defaults", (("k", 0.1, 1.0), ("fmax", 1, 2)), soft))
    with pytest.raises(params.RulesError, match="no default_rules"):
        params.load("no_defaults")


def test_an_entry_point_law(monkeypatch):
    import importlib.metadata as md

    class EP:
        name = "ep_soft"

        def load(self):
            return ForceLaw("ep_soft", SOFT.alleles, soft)

    real = md.entry_points
    monkeypatch.setattr(md, "entry_points",
                        lambda group=None: [EP()] if group == "daedalus.laws" else real())
    assert get_law("ep_soft").spec.size == 7


@pytest.mark.integration
def test_agent_processes_run_a_users_law_by_import_path(user_path, monkeypatch, tmp_path):
    """A real world and agent processes: the agents import the law from the join reply's
    name and their poses equal the batch engine's reference path bit for bit."""
    import asyncio

    from agents.protocol.transport import free_port
    from daedalus.launcher import Launcher
    from world.process import World, WorldOptions
    from world.record import read

    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS), os.environ.get(
        "PYTHONPATH", "")]).rstrip(os.pathsep))
    monkeypatch.setenv("DAEDALUS_LAWS", "user_law_example:CUBIC")  # the agents' owner allows it
    sc = scenario.load("field", robots_count=4, controller_law="user_law_example:CUBIC")
    rules = params.load(sc.controller_law)
    ticks = 12

    async def main() -> int:
        listen = f"tcp/127.0.0.1:{free_port()}"
        world = World(WorldOptions(scenario=sc, run="law", seed=3, listen=listen, expected=4,
                                   rules=np.broadcast_to(rules, (4, rules.size)).copy(),
                                   max_ticks=ticks, run_dir=tmp_path / "run", join_timeout=60))
        task = asyncio.ensure_future(world.run_async())
        await asyncio.wait_for(world.ready.wait(), 30)
        agents = Launcher([0, 1, 2, 3], listen, "law", per_process=2, log_dir=tmp_path / "logs")
        await agents.start()
        stats = await asyncio.wait_for(task, 120)
        await agents.wait(30)
        return stats.coasted

    assert asyncio.run(main()) == 0
    pos = read(tmp_path / "run").positions()  # (T, N, D)
    assert len(pos) == ticks
    eng = BatchEngine(sc, [3], rules)  # WorldOptions.seed is the environment seed
    start = eng.pos[0].copy()
    for t in range(ticks):
        eng.step()
        assert np.array_equal(pos[t], eng.pos[0]), f"pose differs at tick {t + 1}"
    assert np.linalg.norm(pos[-1] - start, axis=-1).min() > 0  # every robot moved


def test_a_users_law_with_a_compiled_kernel_runs_compiled_and_conforms(monkeypatch):
    """examples/custom_law.py's spring with its @njit twin: the engine takes the kernel
    built for it (world.kernel.factory), and the conformance test holds it equal to the
    reference bit for bit. The first run on a machine compiles (about a minute)."""
    from dataclasses import replace

    monkeypatch.syspath_prepend(str(TESTS.parent / "examples"))
    from custom_law import SPRING, spring_kernel

    law = register_law(replace(SPRING, kernel=spring_kernel))
    sc = scenario.load("field", controller_law="spring", robots_count=6, obstacles_count=5,
                       world_steps=5)
    eng = BatchEngine(sc, [1], law.default_rules)
    assert eng.mode == "kernel" and eng._fused_step is not None
    assert check_law(law)["moved"] > 0
    register_law(replace(SPRING, kernel=None))  # leave the plain law registered


def test_a_kernel_must_be_a_compiled_function():
    from dataclasses import replace

    with pytest.raises(LawError, match="numba @njit"):
        register_law(replace(SOFT, name="soft_kernel", kernel=lambda g, b, r, d: 0.0))


def test_a_kernel_cache_that_cannot_be_written_is_one_line(tmp_path):
    """No traceback when the compiled kernel of a user's law cannot be written: exit 2."""
    (tmp_path / "kl.py").write_text(
        "import sys\nfrom dataclasses import replace\n"
        f"sys.path.insert(0, {str(TESTS.parent / 'examples')!r})\n"
        "from custom_law import SPRING, spring_kernel\n"
        "SPRING_K = replace(SPRING, name='springk', kernel=spring_kernel)\n")
    path = tmp_path / "kl.toml"
    path.write_text('[robots]\ncount = 6\n[obstacles]\ncount = 5\n[world]\nsteps = 30\n'
                    '[controller]\nlaw = "kl:SPRING_K"\n')
    env = {**os.environ, "PYTHONPATH": str(tmp_path),
           "DAEDALUS_KERNEL_CACHE": str(path / "not-a-folder")}
    out = subprocess.run([sys.executable, "-m", "daedalus", "batch", "--scenario", str(path),
                          "--runs", "1"], capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 2, out.stderr[-2000:]
    assert "cannot write the kernel" in out.stderr and "Traceback" not in out.stderr
    assert out.stderr.strip().count("\n") == 0
