"""The experiment layer: a grid of curves x paired seeds, their means and paired
differences with standard errors, a CSV + JSON artifact and a picture.

An experiment is a function ``run(curve, seeds) -> {metric: (runs, ...) values, ...}``
(one value, or one row such as one value per goal, per seed, in seed order) and the
curves to run it on. Whatever else ``run`` returns is kept, chunk by chunk in seed
order, in :attr:`Result.chunks`, for an experiment that reports more than the metrics.
Every curve runs on the same seeds, so a curve minus the baseline is a per-seed
difference whose standard error is that of the differences (the paired test), not of two
independent means::

    exp = Experiment("bigger-swarms", my_run, curves=[10, 20, 40], metrics=("reach",),
                     baseline=10, runs=30, seed=1)
    result = run(exp, PoolEvaluator(2), progress=print)
    write(result, Path("out"))          # out/bigger-swarms.csv, .json, .png

``run`` must be importable by its module path when a pool runs it (workers are fresh
processes): a module-level function (or a ``functools.partial`` of one), not a lambda.
Seeds come from ``observer.batch.env_seeds(seed, runs)``, a pure function of (seed, run
index), and are split into chunks so that a pool keeps every worker busy; the chunks of
a curve are put back in seed order. Every experiment of the project runs through
:func:`run` (the offline tables, the online figures batched or through processes, the
rooms, the cul-de-sac grid, the Maxelbot's halting rates) and takes its statistics from
here (:func:`mean_se`, :func:`binomial`, :func:`paired`).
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


def mean_se_columns(values) -> tuple[list, list]:
    """:func:`mean_se` of each column of ``(runs, K)`` values: two lists of K."""
    x = np.asarray(values, np.float64).reshape(len(values), -1)
    pairs = [mean_se(x[:, k]) for k in range(x.shape[1])]
    return [m for m, _ in pairs], [se for _, se in pairs]


def binomial(k: int, n: int) -> tuple[float | None, float | None]:
    """A proportion ``k / n`` and its standard error, sqrt(p (1 - p) / n)."""
    if n == 0:
        return None, None
    p = k / n
    return p, math.sqrt(p * (1.0 - p) / n)


def paired(values, baseline) -> dict:
    """``values - baseline`` run by run (the same seeds, in the same order): the mean
    difference, its standard error, and how many runs came out better and worse.

    ``(runs,)`` values give numbers; ``(runs, K)`` values (one row per seed, such as the
    survivors at each goal) give lists of K, column by column."""
    a, b = np.asarray(values, np.float64), np.asarray(baseline, np.float64)
    if a.shape != b.shape or a.ndim not in (1, 2):
        raise ValueError(f"paired: {a.shape} against {b.shape} runs; both sides must hold "
                         "one value (or one row) per seed")
    d = a - b
    n = d.shape[0]
    mean = d.mean(axis=0) if n else np.full(d.shape[1:], np.nan)
    se = d.std(axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.full(d.shape[1:], np.nan)
    better, worse = (d > 0).sum(axis=0), (d < 0).sum(axis=0)
    if d.ndim == 1:
        return {"difference": float(mean) if n else None,
                "se": float(se) if n > 1 else None,
                "better_runs": int(better), "worse_runs": int(worse)}
    return {"difference": [None if not np.isfinite(v) else float(v) for v in mean],
            "se": [None if not np.isfinite(v) else float(v) for v in se],
            "better_runs": better.tolist(), "worse_runs": worse.tolist()}


# ----------------------------------------------------------------- the grid
@dataclass(frozen=True)
class Experiment:
    """``run(curve, seeds)`` on every curve over the same ``runs`` seeds from ``seed``.

    curves: labels or objects with a ``label``; metrics: the keys of ``run``'s result
    that are reported (each a ``(len(seeds), ...)`` array); baseline: the curve the
    others are paired against (its label), or None; chunk: seeds per task (default: the
    runs split evenly over the evaluator's workers); seeds: the environment seeds
    themselves, where an experiment's artifacts were made on seeds of its own (default:
    ``env_seeds(seed, runs)``).
    """

    name: str
    run: Callable[[object, list[int]], dict]
    curves: Sequence
    metrics: Sequence[str]
    baseline: object = None
    runs: int = 30
    seed: int = 1
    chunk: int | None = None
    seeds: tuple[int, ...] | None = None

    def label(self, curve) -> str:
        return str(getattr(curve, "label", curve))


@dataclass
class Result:
    """Per curve (by label): each metric's values over the seeds, in seed order
    (``values``), and everything ``run`` returned, chunk by chunk in seed order
    (``chunks``)."""

    experiment: Experiment
    seeds: list[int]
    values: dict[str, dict[str, np.ndarray]]
    seconds: dict[str, float] = field(default_factory=dict)
    chunks: dict[str, list[dict]] = field(default_factory=dict)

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
                stat = mean_se if vals[m].ndim == 1 else mean_se_columns
                row[m], row[f"{m}_se"] = stat(vals[m])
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
    return index, got, time.monotonic() - t0


def _duration(seconds: float) -> str:
    """``"42 s"``, ``"3 min"``, ``"1 h 05 min"``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    return f"{int(seconds // 3600)} h {int(seconds % 3600 // 60):02d} min"


def run(exp: Experiment, evaluator=None, progress: Callable[[str], None] | None = None,
        on_chunk: Callable[[object, dict], None] | None = None) -> Result:
    """Every curve of ``exp`` on its seeds; ``progress(line)`` after each finished chunk,
    and ``on_chunk(curve, output)`` with what ``run`` returned for it (for a progress
    display of the experiment's own)."""
    if exp.runs < 1 or not exp.curves:
        raise ValueError(f"experiment {exp.name!r}: give at least one curve and one run")
    labels = [exp.label(c) for c in exp.curves]
    if len(set(labels)) != len(labels):
        raise ValueError(f"experiment {exp.name!r}: two curves share a label: {labels}")
    if exp.baseline is not None and str(exp.baseline) not in labels:
        raise ValueError(f"experiment {exp.name!r}: baseline {exp.baseline!r} is not a "
                         f"curve ({', '.join(labels)})")
    evaluator = evaluator or SerialEvaluator()
    seeds = list(exp.seeds) if exp.seeds is not None else env_seeds(exp.seed, exp.runs)
    if len(seeds) != exp.runs:
        raise ValueError(f"experiment {exp.name!r}: {len(seeds)} seeds for {exp.runs} runs")
    chunk = exp.chunk or max(1, math.ceil(exp.runs / max(1, getattr(evaluator, "workers", 1))))
    parts = [seeds[i:i + chunk] for i in range(0, exp.runs, chunk)]
    tasks = [(exp.run, (c, k), curve, part) for c, curve in enumerate(exp.curves)
             for k, part in enumerate(parts)]
    got: dict[tuple, dict] = {}
    seconds = dict.fromkeys(labels, 0.0)
    started = time.monotonic()
    for done, (index, vals, secs) in enumerate(evaluator.imap(_task, tasks), 1):
        missing = [m for m in exp.metrics if m not in vals]
        if missing:
            raise ValueError(f"experiment {exp.name!r}: run gave no {missing} "
                             f"(it gave {sorted(vals)})")
        for m in exp.metrics:
            if np.ndim(vals[m]) == 0 or len(vals[m]) != len(parts[index[1]]):
                raise ValueError(f"experiment {exp.name!r}: curve {labels[index[0]]!r} "
                                 f"metric {m!r} has {np.size(vals[m])} values for "
                                 f"{len(parts[index[1]])} seeds")
        got[index] = vals
        seconds[labels[index[0]]] += secs
        if on_chunk:
            on_chunk(exp.curves[index[0]], vals)
        if progress:
            left = (time.monotonic() - started) / done * (len(tasks) - done)
            progress(f"{exp.name}: {done}/{len(tasks)} chunks ({labels[index[0]]}, "
                     f"{len(parts[index[1]])} seeds, {secs:.1f} s); about "
                     f"{_duration(left)} left")
    values, chunks = {}, {}
    for c, label in enumerate(labels):
        chunks[label] = [got[(c, k)] for k in range(len(parts))]
        values[label] = {m: np.concatenate([np.asarray(ch[m]) for ch in chunks[label]])
                         for m in exp.metrics}
    return Result(exp, seeds, values, seconds, chunks)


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
    def last(v):  # a metric with one value per goal is drawn at its last one
        return v[-1] if isinstance(v, list) else v

    means = [np.nan if last(r[metric]) is None else last(r[metric]) for r in rows]
    ses = [0.0 if last(r[f"{metric}_se"]) is None else last(r[f"{metric}_se"]) for r in rows]
    ax.bar([r["curve"] for r in rows], means, yerr=ses, capsize=4, color="#4c72b0")
    ax.set_ylabel(metric)
    ax.set_title(f"{result.experiment.name}: {len(result.seeds)} paired seeds (mean ± SE)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
