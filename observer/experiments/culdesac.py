"""The cul-de-sac unit experiment (docs/culdesac.md).

One robot with the corridor's physics starts in a U of corridor obstacles that opens
away from the goal (``world/scenarios/cul-de-sac.toml``), so every straight path to the
goal is blocked and escaping means moving away from the goal first. A *cell* is one
goal model x escape mechanism (x mutation reading x panic patience where they matter),
run on the same ``seeds`` environments for ``ticks`` ticks on the online batch driver
(:mod:`world.online`).

Escape mechanisms (:class:`Cell`):

- ``panic``: the learner "mutate" (§6.5.1): a robot stuck alone mutates its robot-goal
  block at 5% under the mutation ``reading``, at most once per ``patience`` ticks.
- ``gas``: the learner "receive" with gas (§9.3): a robot stuck alone switches to the
  gas-like law for ``gas_ticks`` ticks, once per stage; its later panics are at rate 0
  (null mutations), so the cell measures gas alone and the reading plays no part.
- ``gas+panic`` (not in the default grid): gas, then panics at 5% (the reading matters).
- ``neither``: no learner. Reading and patience play no part.

Every cell starts from the same rules (the scenario's set, unmutated), so the cells
differ only in the goal model and the escape mechanism.

Measured per run (robot 0, the only one): *escape* = the robot's centre leaves the
trap box (the bounding box of the placed obstacles' discs, each grown by the robot
radius, i.e. the region where the engine can flag a collision), at the first tick it
is outside; the side it left by (``x-`` is the cul-de-sac's mouth, ``x+`` its base);
*through* = the engine's collision flag (``inside``: within Ro + robot radius of an
obstacle centre) was set at some tick up to the escape tick, else *around*;
*reached* = within the goal radius at some tick (the run then ends).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numba
import numpy as np

from agents import params
from agents.learner import LearnerConfig
from agents.learner_kinds import learner_of
from observer.evaluators import SerialEvaluator
from observer.experiments.layer import Experiment, binomial, mean_se, run
from observer.experiments.sweeps import PATIENCES
from observer.stepping import Reporter, run_to_end
from world import scenario
from world.online import OnlineEngine, OnlineSetup
from world.scenario import ScenarioError

GOAL_MODELS = ("particle", "constant", "true-distance")
READINGS = ("range", "per-allele")
ESCAPES = ("panic", "gas", "neither")
ESCAPE_CHOICES = ("panic", "gas", "gas+panic", "neither")
PANIC_RATE = 0.05  # thesis line 1183
SIDES = ("x-", "x+", "y-", "y+", "z-", "z+")


@dataclass(frozen=True)
class Cell:
    goal_model: str
    escape: str
    reading: str | None = None  # None where it plays no part (gas, neither)
    patience: int | None = None  # None where it plays no part (neither)

    def learner(self) -> LearnerConfig | None:
        if self.escape == "neither":
            return None
        reading = self.reading or "range"
        if self.escape == "panic":
            return learner_of("mutate", panic_rate=PANIC_RATE, patience=self.patience,
                              mutation=reading)
        rate = PANIC_RATE if self.escape == "gas+panic" else 0.0
        return learner_of("receive", ("gas",), panic_rate=rate, patience=self.patience,
                          mutation=reading)

    @property
    def label(self) -> str:
        parts = [self.goal_model, self.escape]
        if self.reading:
            parts.append(self.reading)
        if self.patience is not None:
            parts.append(f"patience {self.patience}")
        return " ".join(parts)


@dataclass(frozen=True)
class Grid:
    """The grid: goal models x readings x patiences x escapes, deduplicated (a setting
    that plays no part in an escape mechanism is not varied for it)."""

    goal_models: tuple[str, ...] = GOAL_MODELS
    readings: tuple[str, ...] = READINGS
    patiences: tuple[int, ...] = PATIENCES
    escapes: tuple[str, ...] = ESCAPES
    seeds: int = 200
    ticks: int = 2000
    seed: int = 1
    scenario: str = "cul-de-sac"
    rules: str = "default"

    @classmethod
    def quick(cls, **over) -> Grid:
        """A small version for tests: the particle goal, range reading, patience 10."""
        base = dict(goal_models=("particle",), readings=("range",), patiences=(10,),
                    seeds=6, ticks=300)
        return cls(**{**base, **over})

    def __post_init__(self):
        for name, allowed in (("goal_models", GOAL_MODELS), ("readings", READINGS),
                              ("escapes", ESCAPE_CHOICES)):
            values = getattr(self, name)
            bad = [v for v in values if v not in allowed]
            if bad or not values:
                raise ValueError(f"{name}: {bad or 'none given'}; choose from "
                                 f"{', '.join(allowed)}")
        if not self.patiences or any(int(p) < 1 for p in self.patiences):
            raise ValueError("patiences must be integers >= 1")
        if self.seeds < 1 or self.ticks < 1:
            raise ValueError("seeds and ticks must be >= 1")

    def doc(self) -> dict:
        """The grid as a JSON map (the artifact's and ``--json``'s ``grid``)."""
        return {"goal_models": list(self.goal_models), "readings": list(self.readings),
                "patiences": list(self.patiences), "escapes": list(self.escapes),
                "seeds": self.seeds, "ticks": self.ticks, "seed": self.seed,
                "scenario": self.scenario, "rules": self.rules}

    def cells(self) -> list[Cell]:
        out: list[Cell] = []
        for g in self.goal_models:
            for esc in self.escapes:
                if esc == "neither":
                    out.append(Cell(g, esc))
                    continue
                readings = self.readings if esc in ("panic", "gas+panic") else (None,)
                for r in readings:
                    for p in self.patiences:
                        out.append(Cell(g, esc, r, int(p)))
        return out


def trap_box(sc) -> tuple[np.ndarray, np.ndarray]:
    """``(low (D,), high (D,))``: the bounding box of the placed obstacles' discs grown by
    the robot radius (the region in which the engine can flag a collision)."""
    if not sc.obstacles_placed:
        raise ScenarioError(f"{sc.source}: the cul-de-sac experiment needs [obstacles] placed "
                            "(the trap)")
    p = np.array(sc.obstacles_placed, dtype=np.float64)
    d = sc.world_dimension
    reach = p[:, d:d + 1] + sc.robots_radius
    return (p[:, :d] - reach).min(axis=0), (p[:, :d] + reach).max(axis=0)


def cell_scenario(cell: Cell, grid: Grid):
    sc = scenario.load(grid.scenario, world_steps=grid.ticks, goal_model=cell.goal_model)
    if sc.robots_count != 1 or sc.world_stages != 1:
        raise ScenarioError(f"{sc.source}: the cul-de-sac experiment runs one robot in one "
                            f"stage (got {sc.robots_count} robots, {sc.world_stages} stages)")
    return sc


def cell_runs(cell: Cell, seeds: list[int], grid: Grid) -> dict:
    """The experiment layer's ``run``: the cell on those seeds, one batch; per seed
    ``(runs,)``: ``escape_tick`` and ``goal_tick`` (-1: never), ``side`` (the box side of
    the escape, -1: none), ``collided`` (inside an obstacle at some tick), ``through``
    (... up to the escape tick) and ``rules_version`` (mutation events)."""
    numba.set_num_threads(1)
    sc = cell_scenario(cell, grid)
    base = params.load(sc.controller_law, grid.rules)
    oe = OnlineEngine(sc, seeds, OnlineSetup(base, cell.learner(), PANIC_RATE, 0.0))
    lo, hi = trap_box(sc)
    b, d = oe.B, oe.eng.D
    start = oe.eng.pos[:, 0]
    outside = ((start <= lo) | (start >= hi)).any(axis=1)
    if outside.any():
        raise ScenarioError(f"{sc.source}: the robot starts outside the trap box "
                            f"{lo.tolist()} .. {hi.tolist()} in {int(outside.sum())} of "
                            f"{b} seeds; the placed obstacles must enclose the start")
    w = _TrapWatch(oe, lo, hi)
    run_to_end(oe, w)
    version = (oe.state.rules_version.reshape(b, -1).mean(axis=1).astype(np.float64)
               if oe.learning else np.zeros(b))
    return {"escape_tick": w.escape_tick, "goal_tick": w.goal_tick, "side": w.side,
            "collided": w.collided, "through": w.through, "rules_version": version,
            "dims": d}


class _TrapWatch(Reporter):
    """Per run of one robot, step by step: the tick it left the trap box ``lo``..``hi``
    (-1: never) and by which side, the tick it reached the goal, whether it was ever
    inside an obstacle (``collided``) and so before its escape (``through``)."""

    def __init__(self, oe, lo, hi) -> None:
        b = oe.B
        self.oe, self.lo, self.hi, self.d = oe, lo, hi, oe.eng.D
        self.escape_tick = np.full(b, -1, np.int64)
        self.goal_tick = np.full(b, -1, np.int64)
        self.side = np.full(b, -1, np.int64)
        self.collided = np.zeros(b, bool)  # inside an obstacle at some tick so far
        self.through = np.zeros(b, bool)  # ... up to the escape tick

    def after(self, res, live) -> None:
        pos, d = self.oe.eng.pos[:, 0], self.d
        self.collided |= res.inside[:, 0] & live
        below, above = pos < self.lo, pos > self.hi
        new = live & (self.escape_tick < 0) & (below | above).any(axis=1)
        if new.any():
            self.escape_tick[new] = res.tick
            self.through[new] = self.collided[new]
            # the first bound crossed in the order x-, x+, y-, y+ (, z-, z+)
            crossed = np.stack([m for k in range(d) for m in (below[:, k], above[:, k])], 1)
            self.side[new] = np.argmax(crossed[new], axis=1)
        got = live & (self.goal_tick < 0) & res.at_goal[:, 0]
        self.goal_tick[got] = res.tick


def cell_row(index: int, cell: Cell, grid: Grid, v: dict, seconds: float) -> dict:
    """One cell's row from its runs ``v`` (:func:`cell_runs`' arrays over the seeds):
    rates with binomial standard errors."""
    esc = v["escape_tick"] >= 0
    k, n = int(esc.sum()), esc.size
    times = v["escape_tick"][esc].astype(np.float64)
    through, side = v["through"], v["side"]
    row = {"cell": index, "goal_model": cell.goal_model, "escape": cell.escape,
           "reading": cell.reading or "-", "patience": "-" if cell.patience is None
           else cell.patience, "seeds": n, "ticks": grid.ticks, "escaped": k}
    row["escape_rate"], row["escape_se"] = binomial(k, n)
    reached = int((v["goal_tick"] >= 0).sum())
    row["reached_goal"] = reached
    row["goal_rate"], row["goal_se"] = binomial(reached, n)
    row["mean_escape_tick"], row["escape_tick_se"] = mean_se(times)
    row["around"], row["through"] = int((esc & ~through).sum()), int((esc & through).sum())
    row["through_share"], row["through_se"] = binomial(row["through"], k)
    row["exits"] = {s: int((side[esc] == j).sum())
                    for j, s in enumerate(SIDES[:2 * v["dims"]])}
    row["collided"] = int(v["collided"].sum())
    row["collided_rate"], row["collided_se"] = binomial(row["collided"], n)
    row["mutation_events"] = float(v["rules_version"].mean())
    row["seconds"] = round(seconds, 2)
    return row


def _grid_experiment(grid: Grid, cells: list[Cell]) -> Experiment:
    """The grid as an experiment of the layer: every cell on the grid's seeds
    (``seed .. seed + seeds - 1``), one batch per cell."""
    return Experiment("culdesac", partial(cell_runs, grid=grid), cells,
                      ("escape_tick", "goal_tick"), runs=grid.seeds, chunk=grid.seeds,
                      seeds=tuple(range(grid.seed, grid.seed + grid.seeds)))


def run_cell(task: tuple) -> dict:
    """``task = (index, cell, grid)``: the cell's row on the grid's seeds."""
    index, cell, grid = task
    result = run(_grid_experiment(grid, [cell]))
    return cell_row(index, cell, grid, result.chunks[cell.label][0],
                    result.seconds[cell.label])


def run_grid(grid: Grid, evaluator=None, progress=None) -> list[dict]:
    """Every cell of the grid (in cell order) through the experiment layer;
    ``progress(row, done, total)`` per cell."""
    cells = grid.cells()
    cell_scenario(cells[0], grid)  # fail now, with the file's name, not inside a worker
    index = {c.label: i for i, c in enumerate(cells)}
    rows: dict[str, dict] = {}

    def finished(cell: Cell, out: dict) -> None:  # one chunk is the whole cell
        rows[cell.label] = cell_row(index[cell.label], cell, grid, out, 0.0)
        if progress:
            progress(rows[cell.label], len(rows), len(cells))

    result = run(_grid_experiment(grid, cells), evaluator or SerialEvaluator(),
                 on_chunk=finished)
    for label, row in rows.items():
        row["seconds"] = round(result.seconds[label], 2)
    return [rows[c.label] for c in cells]
