"""The experiment layer: paired seeds put back in order, paired statistics, its files."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from observer.evaluators import PoolEvaluator
from observer.experiments.layer import Experiment, binomial, mean_se, paired, run, write


def seeded(curve, seeds):
    """A value that depends on the curve and the seed only (so order can be checked)."""
    s = np.asarray(seeds, np.float64)
    return {"score": curve * 1000.0 + s % 97, "seed": s}


def test_paired_is_the_mean_and_se_of_per_seed_differences():
    a, b = [3.0, 5.0, 4.0, 8.0], [1.0, 5.0, 2.0, 2.0]
    p = paired(a, b)
    d = np.subtract(a, b)
    assert p["difference"] == pytest.approx(d.mean())
    assert p["se"] == pytest.approx(d.std(ddof=1) / 2.0)
    assert (p["better_runs"], p["worse_runs"]) == (3, 0)
    assert paired([1.0], [2.0])["se"] is None
    with pytest.raises(ValueError, match=r"one value \(or one row\) per seed"):
        paired([1.0, 2.0], [1.0, 2.0, 3.0])


def test_a_row_per_seed_pairs_column_by_column():
    a = np.array([[1.0, 4.0], [2.0, 6.0], [3.0, 5.0]])  # (runs, goals)
    b = np.array([[1.0, 1.0], [1.0, 1.0], [1.0, 9.0]])
    p = paired(a, b)
    d = a - b
    assert p["difference"] == pytest.approx(d.mean(axis=0).tolist())
    assert p["se"] == pytest.approx((d.std(axis=0, ddof=1) / np.sqrt(3)).tolist())
    assert (p["better_runs"], p["worse_runs"]) == ([2, 2], [0, 1])


def per_goal(curve, seeds):
    """Two goals per seed, and a note that is not a metric (kept in the chunks)."""
    s = np.asarray(seeds, np.float64)
    return {"reached": np.stack([s % 5 + curve, s % 3 + 2 * curve], axis=1),
            "note": f"{len(seeds)} seeds"}


def test_rows_of_a_metric_per_goal_and_the_chunks_kept():
    exp = Experiment("goals", per_goal, curves=[0, 1], metrics=("reached",), baseline=0,
                     runs=5, seed=2, chunk=2)
    res = run(exp)
    assert res.values["1"]["reached"].shape == (5, 2)
    assert [c["note"] for c in res.chunks["1"]] == ["2 seeds", "2 seeds", "1 seeds"]
    rows = {r["curve"]: r for r in res.rows()}
    assert rows["1"]["reached_vs_0"] == pytest.approx([1.0, 2.0])
    assert rows["1"]["reached_better_runs"] == [5, 5]
    assert len(rows["0"]["reached"]) == len(rows["0"]["reached_se"]) == 2


def test_seeds_of_its_own():
    exp = Experiment("own", seeded, curves=[1], metrics=("seed",), runs=3, seeds=(7, 8, 9))
    assert run(exp).values["1"]["seed"].tolist() == [7.0, 8.0, 9.0]
    with pytest.raises(ValueError, match="2 seeds for 3 runs"):
        run(Experiment("own", seeded, curves=[1], metrics=("seed",), runs=3, seeds=(7, 8)))


def test_mean_se_and_binomial():
    assert mean_se([]) == (None, None)
    assert mean_se([2.0, np.nan]) == (2.0, None)  # non-finite values are left out
    m, se = mean_se([1.0, 3.0])
    assert (m, se) == (2.0, pytest.approx(1.0))
    assert binomial(0, 0) == (None, None)
    assert binomial(1, 4) == (0.25, pytest.approx(np.sqrt(0.25 * 0.75 / 4)))


def test_chunks_come_back_in_seed_order_and_pair_against_the_baseline():
    exp = Experiment("order", seeded, curves=[1, 2, 3], metrics=("score", "seed"),
                     baseline=1, runs=7, seed=4, chunk=2)
    res = run(exp)
    for label in ("1", "2", "3"):
        assert res.values[label]["seed"].tolist() == [float(s) for s in res.seeds]
    rows = {r["curve"]: r for r in res.rows()}
    assert "score_vs_1" not in rows["1"]
    assert rows["3"]["score_vs_1"] == pytest.approx(2000.0)  # the seeds cancel exactly
    assert rows["3"]["score_vs_1_se"] == pytest.approx(0.0)
    assert rows["2"]["score_better_runs"] == 7


def test_a_pool_gives_the_serial_result():
    exp = Experiment("pool", seeded, curves=[1, 2], metrics=("score",), runs=5, seed=9)
    serial = run(exp)
    pool = PoolEvaluator(2)
    try:
        pooled = run(exp, pool)
    finally:
        pool.close()
    for label in serial.values:
        assert np.array_equal(serial.values[label]["score"], pooled.values[label]["score"])


def test_mistakes_are_named():
    with pytest.raises(ValueError, match="baseline 5 is not a curve"):
        run(Experiment("x", seeded, curves=[1, 2], metrics=("score",), baseline=5, runs=2))
    with pytest.raises(ValueError, match="gave no"):
        run(Experiment("x", seeded, curves=[1], metrics=("speed",), runs=2))
    with pytest.raises(ValueError, match="share a label"):
        run(Experiment("x", seeded, curves=[1, 1], metrics=("score",), runs=2))

    def short(curve, seeds):
        return {"score": [1.0]}

    with pytest.raises(ValueError, match="1 values for 3 seeds"):
        run(Experiment("x", short, curves=[1], metrics=("score",), runs=3, chunk=3))


def test_write_gives_a_csv_a_json_and_a_picture(tmp_path):
    exp = Experiment("files", seeded, curves=[1, 2], metrics=("score",), baseline=1, runs=3)
    paths = write(run(exp), tmp_path)
    rows = list(csv.DictReader(open(paths["csv"])))
    assert [r["curve"] for r in rows] == ["1", "2"]
    doc = json.loads(paths["json"].read_text())
    assert doc["values"]["2"]["score"] == run(exp).values["2"]["score"].tolist()
    assert doc["rows"][1]["score_vs_1"] == pytest.approx(1000.0)
    assert paths["png"].stat().st_size > 1000
