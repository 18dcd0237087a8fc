"""The EA run: determinism, kill -9 and resume, Dask, the CLI's errors."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from observer.ea import EAConfig
from observer.evaluators import SerialEvaluator
from observer.evolution import Evolution, EvolutionError, read_bounds
from observer.fitness import evaluate
from tests.integration.harness import wait_until
from world import scenario

SMALL = {"robots_count": 8, "obstacles_count": 8, "world_steps": 60}
SMALL_ARGS = ["--robots", "8", "--obstacles", "8", "--steps", "60"]


def _run(out, generations=4, seed=5):
    ev = Evolution(out, "lj", EAConfig(population=6, generations=generations, envs=2), seed,
                   overrides=SMALL)
    return ev.run(SerialEvaluator())


def test_same_seed_same_evolution(tmp_path):
    a, b = _run(tmp_path / "a"), _run(tmp_path / "b")
    assert np.array_equal(a.population, b.population)
    assert a.history[-1]["best"] == b.history[-1]["best"]
    c = _run(tmp_path / "c", seed=6)
    assert not np.array_equal(a.population, c.population)


def test_history_and_files(tmp_path):
    st = _run(tmp_path / "r")
    assert [h["generation"] for h in st.history] == [1, 2, 3, 4]
    best = [h["best_so_far"] for h in st.history]
    assert best == sorted(best, reverse=True)  # elitism: best so far never worsens
    doc = json.loads((tmp_path / "r" / "best.json").read_text())
    assert doc["provenance"]["kind"] == "evolved" and len(doc["params"]) == 13
    assert len((tmp_path / "r" / "history.csv").read_text().splitlines()) == 5


def test_penalty_is_deterministic_and_per_environment():
    sc = scenario.load("field", **SMALL)
    from agents import params

    g = params.load("lj", "lj-handset")
    both = evaluate(sc, np.stack([g, g]), [11, 12])
    alone = evaluate(sc, g, [12])
    assert both.shape == (2, 2) and np.array_equal(both[0], both[1])
    assert both[0, 1] == alone[0, 0]


@pytest.mark.parametrize("p,workers,envs", [(100, 2, 5), (88, 2, 5), (85, 2, 5), (7, 2, 5),
                                            (1, 4, 5), (300, 3, 1), (50, 8, 10)])
def test_tasks_cover_every_individual_and_keep_workers_busy(p, workers, envs):
    from observer.evolution import _chunks

    parts = _chunks(p, workers, envs)
    assert [i for s in parts for i in range(s.start, s.stop)] == list(range(p))
    sizes = [s.stop - s.start for s in parts]
    assert min(sizes) >= 1 and max(sizes) - min(sizes) <= 1
    assert len(parts) == p or len(parts) % workers == 0  # no lone task in the last round


class _Forgetful(dict):
    """A memo that never remembers: every genome is run again."""

    def update(self, *a, **kw):
        pass

    def __contains__(self, key):
        return False


def test_unchanged_copies_are_looked_up_not_rerun(tmp_path, monkeypatch):
    """The fitness memo changes nothing but the work: same history, fewer runs."""
    ev = Evolution(tmp_path / "m", "lj", EAConfig(population=8, generations=6, envs=2), 5,
                   overrides=SMALL)
    st = ev.run(SerialEvaluator())
    runs = []
    orig = Evolution._evaluate

    def counting(self, evaluator, genomes):
        runs.append(len(genomes))
        if isinstance(self.memo, _Forgetful):
            from observer.evolution import _chunks, evaluate_task

            parts = _chunks(len(genomes), evaluator.workers, len(self.env_seeds))
            tasks = [(self.scenario, genomes[s], self.env_seeds, self.weights) for s in parts]
            return np.concatenate(evaluator.map(evaluate_task, tasks), axis=0).mean(axis=1)
        return orig(self, evaluator, genomes)

    monkeypatch.setattr(Evolution, "_evaluate", counting)
    plain = Evolution(tmp_path / "p", "lj", EAConfig(population=8, generations=6, envs=2), 5,
                      overrides=SMALL)
    plain.memo = _Forgetful()
    st2 = plain.run(SerialEvaluator())
    assert np.array_equal(st.population, st2.population)
    assert [h["best"] for h in st.history] == [h["best"] for h in st2.history]
    assert [h["mean"] for h in st.history] == [h["mean"] for h in st2.history]
    assert ev.evaluated < sum(runs)  # some children were unchanged copies
    assert sum(h["evaluated"] for h in st.history) == ev.evaluated


def _cli(args, **kw):
    return subprocess.Popen([sys.executable, "-m", "daedalus", "evolve", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def test_kill_and_resume_equals_unbroken(tmp_path):
    """Kill -9 mid-run once a checkpoint is on disk, resume, compare with an unbroken run.

    The broken run is asked for far more generations than it gets, so it is still running
    when it is killed however fast or slow the machine; the resumed run is then told where
    to stop (``--generations``, which only sets where the run ends: every generation's
    randomness depends on the seed and its index alone) and the unbroken run does the same
    number of generations from the start."""
    base = ["--population", "6", "--envs", "2", "--seed", "9", "--workers", "1", "--no-plots",
            "--robots", "8", "--obstacles", "8", "--steps", "1500"]
    broken = _cli([*base, "--generations", "500", "--out", str(tmp_path / "broken")])
    ckpt = tmp_path / "broken" / "checkpoint.json"

    def on_disk():
        return ckpt.exists() and json.loads(ckpt.read_text())["generation"] >= 2

    try:
        wait_until(lambda: broken.poll() is not None or on_disk(), 600, "generation 2 on disk")
        assert broken.poll() is None, "the run ended before the kill: " + broken.stderr.read()
        os.kill(broken.pid, signal.SIGKILL)
    finally:
        if broken.poll() is None:
            broken.kill()
        broken.wait(timeout=60)
    assert broken.returncode == -signal.SIGKILL
    done = json.loads(ckpt.read_text())["generation"]
    assert 2 <= done < 500
    total = done + 3
    resumed = _cli(["--resume", str(tmp_path / "broken"), "--generations", str(total),
                    "--no-plots"])
    _, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    # It went on from the checkpoint (its first generation is the one after), not from 1.
    ran = [line.split()[1].rstrip(":") for line in err.splitlines()
           if line.startswith("generation ")]
    assert ran == [f"{g}/{total}" for g in range(done + 1, total + 1)], err
    whole = _cli([*base, "--generations", str(total), "--out", str(tmp_path / "whole")])
    _, err = whole.communicate(timeout=600)
    assert whole.returncode == 0, err
    a = json.loads((tmp_path / "whole" / "checkpoint.json").read_text())
    b = json.loads(ckpt.read_text())
    assert a["generation"] == b["generation"] == total
    assert a["population"] == b["population"] and a["penalty"] == b["penalty"]
    assert [h["best"] for h in a["history"]] == [h["best"] for h in b["history"]]
    assert [h["mean"] for h in a["history"]] == [h["mean"] for h in b["history"]]


def test_dask_local_cluster_matches_serial(tmp_path):
    distributed = pytest.importorskip("distributed")
    from observer.evaluators import DaskEvaluator

    cfg = EAConfig(population=4, generations=2, envs=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        ev = Evolution(tmp_path / "d", "lj", cfg, 3, overrides=SMALL)
        d = ev.run(DaskEvaluator(client))
    s = Evolution(tmp_path / "s", "lj", cfg, 3, overrides=SMALL).run(SerialEvaluator())
    assert np.array_equal(d.population, s.population) and np.array_equal(d.penalty, s.penalty)


def test_bounds_file(tmp_path):
    good = tmp_path / "b.json"
    good.write_text(json.dumps({"fr": [0.2, 0.6]}))
    low, high = read_bounds("lj", good)
    assert low[-1] == 0.2 and high[-1] == 0.6 and low[0] == 1.0
    for text in ('{"nope": [1, 2]}', '{"fr": [0.5, 2.0]}', '{"fr": [0.6, 0.2]}', "[1]", "{"):
        good.write_text(text)
        with pytest.raises(EvolutionError):
            read_bounds("lj", good)


def test_cli_user_errors_are_one_line(tmp_path):
    bad = tmp_path / "bounds.json"
    bad.write_text('{"eps_r": [0, 50]}')
    for args in (["--bounds", str(bad)], ["--resume", str(tmp_path / "missing")],
                 ["--pm", "2"]):
        p = _cli([*args, "--out", str(tmp_path / "o")])
        out, err = p.communicate(timeout=60)
        assert p.returncode == 2, err
        assert "Traceback" not in err
        assert err.strip().splitlines()[-1].startswith("daedalus evolve: error:"), err
