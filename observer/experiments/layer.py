"""The experiment layer: a grid of curves x paired seeds, their means and paired
differences with standard errors, a CSV + JSON artifact and a picture.

An experiment is a function ``run(curve, seeds) -> {metric: (runs,) values}`` (one value
per seed, in seed order) and the curves to run it on. Every curve runs on the same seeds,
so a curve minus the baseline is a per-seed difference whose standard error is that of
the differences (the paired test), not of two independent means::

    exp = Experiment("bigger-swarms", my_run, curves=[10, 20, 40], metrics=("reach",),
                     baseline=10, runs=30, seed=1)
    result = run(exp, PoolEvaluator(2), progress=print)
    write(result, Path("out"))          # out/bigger-swarms.csv, .json, .png

``run`` must be importable by its module path when a pool runs it (workers are fresh
processes): a module-level function, not a lambda. Seeds come from
``observer.batch.env_seeds(seed, runs)``, a pure function of (seed, run index), and are
split into chunks so that a pool keeps every worker busy; the chunks of a curve are put
back in seed order. The culdesac, rooms and offline experiments take their statistics
from here (:func:`mean_se`, :func:`binomial`, :func:`paired`).
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from observer.batch import env_seeds
from observer.evaluators import SerialEvaluator


# ----------------------------------------------------------------- statistics
def mean_se(values) -> tuple[float | None, float | None]:
    """The mean of the finite values and its standard error (None when undefined)."""
    x = np.asarray(values, np.float64)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return None, None
    se = float(x.std(ddof=1) / np.sqrt(x.size)) if x.size > 1 else None
    return float(x.mean()), se


def binomial(k: int, n: int) -> tuple[float | None, float | None]:
    """A proportion ``k / n`` and its standard error, sqrt(p (1 - p) / n)."""
    if n == 0:
        return None, None
    p = k / n
    return p, math.sqrt(p * (1.0 - p) / n)


def paired(values, baseline) -> dict:
    """``values - baseline`` run by run (the same seeds, in the same order): the mean
    difference, its standard error, and how many runs came out better and worse."""
    a, b = np.asarray(values, np.float64), np.asarray(baseline, np.float64)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"paired: {a.shape} against {b.shape} runs; both sides must hold "
                         "one value per seed")
    d = a - b
    se = float(d.std(ddof=1) / np.sqrt(d.size)) if d.size > 1 else None
    return {"difference": float(d.mean()) if d.size else None, "se": se,
            "better_runs": int((d > 0).sum()), "worse_runs": int((d < 0).sum())}


# ----------------------------------------------------------------- the grid
@dataclass(frozen=True)
class Experiment:
    """``run(curve, seeds)`` on every curve over the same ``runs`` seeds from ``seed``.

    curves: labels or objects with a ``label``; metrics: the keys of ``run``'s result
    that are reported (each a ``(len(seeds),)`` array); baseline: the curve the others
    are paired against (its label), or None; chunk: seeds per task (default: the runs
    split evenly over the evaluator's workers).
    """

    name: str
    run: Callable[[object, list[int]], dict]
    curves: Sequence
    metrics: Sequence[str]
    baseline: object = None
    runs: int = 30
    seed: int = 1
    chunk: int | None = None

    def label(self, curve) -> str:
        return str(getattr(curve, "label", curve))


@dataclass
class Result:
    """Per curve (by label): each metric's values over the seeds, in seed order."""

    experiment: Experiment
    seeds: list[int]
    values: dict[str, dict[str, np.ndarray]]
    seconds: dict[str, float] = field(default_factory=dict)

    def rows(self) -> list[dict]:
        """One row per curve: each metric's mean and SE, and, against the baseline, its
        paired difference, SE and better/worse runs."""
        exp = self.experiment
        base = None if exp.baseline is None else self.values.get(str(exp.baseline))
        out = []
        for label, vals in self.values.items():
            row = {"curve": label, "runs": len(self.seeds),
                   "seconds": round(self.seconds.get(label, 0.0), 2)}
            for m in exp.metrics:
                row[m], row[f"{m}_se"] = mean_se(vals[m])
                if base is not None and label != str(exp.baseline):
                    p = paired(vals[m], base[m])
                    row.update({f"{m}_vs_{exp.baseline}": p["difference"],
                                f"{m}_vs_{exp.baseline}_se": p["se"],
                                f"{m}_better_runs": p["better_runs"],
                                f"{m}_worse_runs": p["worse_runs"]})
            out.append(row)
        return out


def _task(task: tuple) -> tuple:
    """One chunk of one curve (picklable: a pool's workers run it)."""
    fn, index, curve, seeds = task
    t0 = time.monotonic()
    got = fn(curve, list(seeds))
    return index, {k: np.asarray(v) for k, v in got.items()}, time.monotonic() - t0


def run(exp: Experiment, evaluator=None, progress: Callable[[str], None] | None = None
        ) -> Result:
    """Every curve of ``exp`` on its seeds; ``progress(line)`` after each finished chunk."""
    if exp.runs < 1 or not exp.curves:
        raise ValueError(f"experiment {exp.name!r}: give at least one curve and one run")
    labels = [exp.label(c) for c in exp.curves]
    if len(set(labels)) != len(labels):
        raise ValueError(f"experiment {exp.name!r}: two curves share a label: {labels}")
    if exp.baseline is not None and str(exp.baseline) not in labels:
        raise ValueError(f"experiment {exp.name!r}: baseline {exp.baseline!r} is not a "
                         f"curve ({', '.join(labels)})")
    evaluator = evaluator or SerialEvaluator()
    seeds = env_seeds(exp.seed, exp.runs)
    chunk = exp.chunk or max(1, math.ceil(exp.runs / max(1, getattr(evaluator, "workers", 1))))
    parts = [seeds[i:i + chunk] for i in range(0, exp.runs, chunk)]
    tasks = [(exp.run, (c, k), curve, part) for c, curve in enumerate(exp.curves)
             for k, part in enumerate(parts)]
    got: dict[tuple, dict] = {}
    seconds = dict.fromkeys(labels, 0.0)
    for done, (index, vals, secs) in enumerate(evaluator.imap(_task, tasks), 1):
        missing = [m for m in exp.metrics if m not in vals]
        if missing:
            raise ValueError(f"experiment {exp.name!r}: run gave no {missing} "
                             f"(it gave {sorted(vals)})")
        got[index] = vals
        seconds[labels[index[0]]] += secs
        if progress:
            progress(f"{exp.name}: {done}/{len(tasks)} chunks ({labels[index[0]]}, "
                     f"{len(parts[index[1]])} seeds, {secs:.1f} s)")
    values = {}
    for c, label in enumerate(labels):
        values[label] = {m: np.concatenate([got[(c, k)][m] for k in range(len(parts))])
                         for m in exp.metrics}
        for m, v in values[label].items():
            if v.shape != (exp.runs,):
                raise ValueError(f"experiment {exp.name!r}: curve {label!r} metric {m!r} "
                                 f"has {v.shape[0]} values for {exp.runs} seeds")
    return Result(exp, seeds, values, seconds)


# ----------------------------------------------------------------- output
def write(result: Result, out: Path, picture: str | None = None) -> dict[str, Path]:
    """``out/NAME.csv`` (one row per curve), ``out/NAME.json`` (the rows, the seeds and
    every run's values) and ``out/NAME.png`` (metric ``picture``, default the first:
    each curve's mean with its standard error). Returns the paths written."""
    exp = result.experiment
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = result.rows()
    paths = {"csv": out / f"{exp.name}.csv", "json": out / f"{exp.name}.json"}
    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(paths["csv"], "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: "" if r.get(k) is None else r.get(k) for k in fields})
    doc = {"experiment": exp.name, "runs": exp.runs, "seed": exp.seed,
           "baseline": None if exp.baseline is None else str(exp.baseline),
           "metrics": list(exp.metrics), "seeds": result.seeds, "rows": rows,
           "values": {c: {m: v.tolist() for m, v in vals.items()}
                      for c, vals in result.values.items()}}
    paths["json"].write_text(json.dumps(doc, indent=1) + "\n")
    paths["png"] = plot(result, out / f"{exp.name}.png", picture or exp.metrics[0])
    return paths


def plot(result: Result, path: Path, metric: str) -> Path:
    """A bar per curve: the mean of ``metric`` with its standard error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result.rows()
    fig, ax = plt.subplots(figsize=(max(4.0, 1.2 * len(rows)), 3.2))
    means = [np.nan if r[metric] is None else r[metric] for r in rows]
    ses = [0.0 if r[f"{metric}_se"] is None else r[f"{metric}_se"] for r in rows]
    ax.bar([r["curve"] for r in rows], means, yerr=ses, capsize=4, color="#4c72b0")
    ax.set_ylabel(metric)
    ax.set_title(f"{result.experiment.name}: {len(result.seeds)} paired seeds (mean ± SE)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
