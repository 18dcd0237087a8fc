"""``daedalus experiment culdesac``: the cul-de-sac unit experiment (docs/culdesac.md).

One robot in a U of corridor obstacles that opens away from the goal
(``world/scenarios/cul-de-sac.toml``), run on the online batch driver for each goal
model x escape mechanism (panic, gas, neither) x mutation reading x panic patience
(:mod:`observer.experiments.culdesac`; docs/culdesac.md). Writes ``culdesac.md`` (a
table with binomial standard errors) and ``culdesac.csv`` into ``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from daedalus.cli.artifact_opt import add_artifact_option
from daedalus.cli.common import positive_int
from daedalus.cli.errors import UserError


def _names(text: str) -> tuple[str, ...]:
    values = tuple(v.strip() for v in text.split(",") if v.strip())
    if not values:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list, got {text!r}")
    return values


def _ints(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in _names(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected integers like 5,10,20, got {text!r}") from None
    if any(v < 1 for v in values):
        raise argparse.ArgumentTypeError(f"expected integers >= 1, got {text!r}")
    return values


def add_parser(kinds) -> None:
    # the defaults of observer.experiments.culdesac, spelled out so building the parser
    # imports nothing heavy (tests/test_culdesac.py holds them equal)
    cd = kinds.add_parser("culdesac", help="one robot in a U-shaped trap: escape rate per goal "
                          "model x escape x reading x patience")
    cd.add_argument("--seeds", type=positive_int, help="runs per cell (default 200; quick 6)")
    cd.add_argument("--ticks", type=positive_int, help="ticks per run (default 2000; quick 300)")
    cd.add_argument("--seed", type=int, default=1,
                    help="first seed (default 1; cells share the seeds)")
    cd.add_argument("--goal-models", type=_names,
                    help="goal models (default particle,constant,true-distance; quick particle)")
    cd.add_argument("--readings", type=_names,
                    help="mutation readings (default range,per-allele; quick range)")
    cd.add_argument("--patiences", type=_ints,
                    help="panic patience values (default 5,10,20,40,80; quick 10)")
    cd.add_argument("--escapes", type=_names, help="escape mechanisms of panic,gas,gas+panic,"
                    "neither (default panic,gas,neither)")
    cd.add_argument("--scenario", default="cul-de-sac",
                    help="the trap: a built-in name or a .toml file with [obstacles] placed "
                         "(default cul-de-sac)")
    cd.add_argument("--rules", default="default",
                    help="parameter set of the robot (default: the shipped one)")
    cd.add_argument("--workers", type=positive_int, default=1,
                    help="local processes, cells run in parallel (default 1)")
    cd.add_argument("--quick", action="store_true",
                    help="small version for tests: particle goal, range reading, patience 10, "
                         "the three escapes, 6 seeds of 300 ticks")
    cd.add_argument("--out", type=Path,
                    help="output directory (default runs/experiment-culdesac-TIME)")
    cd.add_argument("--json", action="store_true", help="print the results as JSON")
    add_artifact_option(cd)
    cd.set_defaults(func=main)


def main(args) -> int:
    from daedalus.cli.study_run import StudyRun
    from observer.experiments.culdesac import Grid, run_grid
    from observer.experiments.culdesac_report import write_outputs

    over = {k: v for k, v in (("seeds", args.seeds), ("ticks", args.ticks),
                              ("goal_models", args.goal_models), ("readings", args.readings),
                              ("patiences", args.patiences), ("escapes", args.escapes)) if v}
    over.update(seed=args.seed, scenario=args.scenario, rules=args.rules)
    try:
        grid = Grid.quick(**over) if args.quick else Grid(**over)
    except ValueError as exc:
        raise UserError(f"experiment culdesac: {exc}") from None
    cells = grid.cells()
    with StudyRun(args, "culdesac") as run:
        run.say(f"culdesac: {len(cells)} cells x {grid.seeds} seeds x {grid.ticks} ticks "
                f"({run.workers} worker{'s' if run.workers > 1 else ''}) ...")

        def progress(row: dict, done: int, total: int) -> None:
            run.say(f"  [{done}/{total}] {row['goal_model']} {row['escape']} {row['reading']} "
                    f"patience {row['patience']}: escaped {row['escaped']}/{row['seeds']} "
                    f"({100 * row['escape_rate']:.0f}%), reached goal {row['reached_goal']}, "
                    f"{row['seconds']:.1f} s; about {run.left(done, total):.0f} s left")

        rows = run_grid(grid, run.evaluator, progress)
    title = (f"Cul-de-sac unit experiment ({'quick' if args.quick else 'full'} grid: "
             f"{grid.seeds} seeds from {grid.seed}, {grid.ticks} ticks, {grid.scenario})")
    files = write_outputs(run.out, rows, title, run.wall, run.workers)
    result = {"out": str(run.out), "cells": len(rows), "seconds": round(run.wall, 1),
              "files": [str(f) for f in files], "rows": rows, "grid": grid.doc()}

    def text() -> str:
        best = max(rows, key=lambda r: r["escape_rate"])
        return (f"{len(rows)} cells in {run.wall:.0f} s; highest escape rate "
                f"{100 * best['escape_rate']:.1f}% ({best['goal_model']} {best['escape']} "
                f"{best['reading']} patience {best['patience']}); table in {files[-1]}")

    return run.finish(result, text, quick=bool(args.quick))
