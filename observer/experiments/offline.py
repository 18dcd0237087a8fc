"""The Chapter 5 performance study: both laws x robots x obstacles x runs, +/- safety zone.

Each cell (law, safety zone, robots, obstacles) is one curve of the experiment layer
and one task: ``runs`` environments of the offline field on the batch engine with the
law's default parameter set (the evolved one when shipped), measured by the
performance module. Cells are spread over the evaluator's workers (a process pool by
default). Environment seeds derive from (seed, cell-independent run index), so the same
obstacle layouts are shared by both laws and both safety settings of a (robots,
obstacles) pair.
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numba
import numpy as np

from agents import params
from observer.batch import run_seeds
from observer.experiments.layer import Experiment, paired, run
from observer.metrics import aggregate
from observer.thesis_offline import COUNTS, thesis_value
from world import scenario

# Figs 5.4/5.5 (and 5.7/5.8 with the safety zone): 20 and 100 robots through 100 obstacles.
SERIES_CELLS = {(20, 100), (100, 100)}
METRICS = ("collisions", "connectivity", "reachability", "time_to_goal")


@dataclass(frozen=True)
class OfflineGrid:
    robots: tuple[int, ...] = COUNTS
    obstacles: tuple[int, ...] = COUNTS
    runs: int = 50
    laws: tuple[str, ...] = ("newtonian", "lj")
    safety: tuple[bool, ...] = (False, True)
    steps: int = 2000
    seed: int = 1
    rules: dict = field(default_factory=dict)  # law -> parameter set name or path

    @classmethod
    def quick(cls, **kw) -> OfflineGrid:
        """A small grid for the test suite: every table gets cells, briefly."""
        base = dict(robots=(20, 100), obstacles=(20, 100), runs=2, steps=300)
        base.update(kw)
        return cls(**base)

    def cells(self) -> list[tuple[str, bool, int, int]]:
        out = [(law, s, r, o) for law in self.laws for s in self.safety
               for r in self.robots for o in self.obstacles]
        # Biggest first, so the pool's last tasks are short ones.
        return sorted(out, key=lambda c: -c[2] * (c[3] + 20))


PAIRED_METRICS = ("collisions", "connectivity", "reachability", "reachability_ever")
BATCH = 25  # environments per batch engine


@dataclass(frozen=True)
class Cell:
    """One cell of the grid: a law, the safety zone on or off, robots, obstacles."""

    law: str
    safety: bool
    robots: int
    obstacles: int

    @property
    def label(self) -> str:
        return (f"{self.law} {'safety' if self.safety else 'plain'} "
                f"{self.robots}r {self.obstacles}o")


def cell_runs(cell: Cell, seeds: list[int], grid: OfflineGrid) -> dict:
    """The experiment layer's ``run``: the cell's field on those environment seeds, in
    batches of ``BATCH``; each paired metric ``(runs,)`` and the runs' ``RunMetrics``."""
    numba.set_num_threads(1)
    sc = scenario.load("field", controller_law=cell.law, robots_count=cell.robots,
                       obstacles_count=cell.obstacles, obstacles_safety_zone=cell.safety,
                       world_steps=grid.steps)
    rules = params.load(cell.law, grid.rules.get(cell.law, "default"))
    runs = run_seeds(sc, rules, seeds, batch=BATCH)
    return {**{m: np.array([getattr(r, m) for r in runs], np.float64)
               for m in PAIRED_METRICS}, "runs": runs}


def cell_row(cell: Cell, grid: OfflineGrid, runs: list, seconds: float) -> dict:
    """One cell's row: the performance module's means over its runs."""
    agg = aggregate(runs)
    row = {
        "law": cell.law, "safety_zone": cell.safety, "robots": cell.robots,
        "obstacles": cell.obstacles, "runs": agg["runs"], "steps": grid.steps,
        "collisions": agg["collisions"]["mean"], "connectivity": agg["connectivity"]["mean"],
        "reachability": agg["reachability"]["mean"],
        "reachability_ever": agg["reachability_ever"]["mean"],
        "time_to_goal": None if agg["time_to_goal"] is None else agg["time_to_goal"]["mean"],
        "time_to_goal_runs": agg["time_to_goal_runs"],
        "collisions_std": agg["collisions"]["std"], "reachability_std": agg["reachability"]["std"],
        "rules": str(params.resolve(cell.law, grid.rules.get(cell.law, "default")).name),
        "seconds": round(seconds, 2),
        # per run, in seed order: the same layouts in both laws' cells (paired below)
        "runs_values": {m: [getattr(r, m) for r in runs] for m in PAIRED_METRICS},
    }
    if (cell.robots, cell.obstacles) in SERIES_CELLS:
        row["connectivity_series"] = np.mean([r.connectivity_series for r in runs], axis=0)
        row["at_goal_series"] = np.mean([r.at_goal_series for r in runs], axis=0)
    return row


def run_grid(grid: OfflineGrid, evaluator, progress: Callable[[dict], None] | None = None
             ) -> list[dict]:
    """Every cell of the grid, in the order of :meth:`OfflineGrid.cells`, through the
    experiment layer (one task per cell, its ``runs`` seeds shared by every cell);
    ``progress(row)`` as each cell finishes."""
    cells = [Cell(*c) for c in grid.cells()]
    exp = Experiment("offline", partial(cell_runs, grid=grid), cells, PAIRED_METRICS,
                     runs=grid.runs, seed=grid.seed, chunk=grid.runs)
    rows: dict[str, dict] = {}

    def finished(cell: Cell, out: dict) -> None:  # one chunk is the whole cell
        rows[cell.label] = cell_row(cell, grid, out["runs"], 0.0)
        if progress:
            progress(rows[cell.label])

    result = run(exp, evaluator, on_chunk=finished)
    for label, row in rows.items():
        row["seconds"] = round(result.seconds[label], 2)
    return [rows[c.label] for c in cells]


def paired_differences(rows: list[dict], law: str = "lj", baseline: str = "newtonian"
                       ) -> list[dict]:
    """``law`` - ``baseline`` per cell (safety, robots, obstacles) on the same layouts:
    for each metric the mean over runs of the per-run difference and its standard error
    (sample sd / sqrt(runs)). Cells whose runs differ in number are skipped."""
    cells = {(r["law"], r["safety_zone"], r["robots"], r["obstacles"]): r for r in rows}
    out = []
    for (lw, safety, robots, obstacles), row in sorted(cells.items()):
        base = cells.get((baseline, safety, robots, obstacles))
        if lw != law or base is None or "runs_values" not in row:
            continue
        entry = {"law": law, "baseline": baseline, "safety_zone": safety, "robots": robots,
                 "obstacles": obstacles}
        for m in PAIRED_METRICS:
            a = np.asarray(row["runs_values"][m], np.float64)
            b = np.asarray(base["runs_values"][m], np.float64)
            if a.shape != b.shape or a.size < 2:
                break
            d = paired(a, b)
            entry[f"{m}_difference"] = d["difference"]
            entry[f"{m}_se"] = d["se"]
        else:
            out.append(entry)
    return out


def write_paired_csv(pairs: list[dict], path: Path) -> Path:
    cols = ["law", "baseline", "safety_zone", "robots", "obstacles"] + [
        f"{m}_{k}" for m in PAIRED_METRICS for k in ("difference", "se")]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, cols)
        w.writeheader()
        w.writerows(pairs)
    return Path(path)


CSV_COLUMNS = ["law", "safety_zone", "robots", "obstacles", "runs", "steps", "collisions",
               "connectivity", "reachability", "reachability_ever", "time_to_goal",
               "time_to_goal_runs",
               "collisions_std", "reachability_std", "thesis_collisions", "thesis_connectivity",
               "thesis_reachability", "thesis_time_to_goal", "rules", "seconds"]


def write_csv(rows: list[dict], path: Path) -> Path:
    """One row per cell with the thesis' value beside each of ours."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, CSV_COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in sorted(rows, key=lambda r: (r["law"], r["safety_zone"], r["robots"],
                                             r["obstacles"])):
            full = dict(r)
            for m in METRICS:
                full[f"thesis_{m}"] = thesis_value(r["law"], r["safety_zone"], m, r["robots"],
                                                   r["obstacles"])
            w.writerow(full)
    return Path(path)
