"""``daedalus experiment offline|online``: the thesis' result tables and figures.

``offline`` runs the Chapter 5 study on the batch engine and writes ``offline.csv``,
``tables.md`` (ours beside the thesis in every cell) and the PNG figures 5.4/5.5
(5.7/5.8 with the safety zone). ``--quick`` is a small version for the test suite.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from daedalus.cli.artifact_opt import add_artifact_option
from daedalus.cli.common import DefaultsHelp, positive_int
from daedalus.cli.errors import UserError


def _counts(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected counts like 20,40,60, got {text!r}") from None
    if not values or any(v < 0 for v in values):
        raise argparse.ArgumentTypeError(f"expected counts like 20,40,60, got {text!r}")
    return values


def add_parser(sub) -> None:
    p = sub.add_parser("experiment", help="reproduce the thesis' tables and figures")
    kinds = p.add_subparsers(dest="kind", metavar="KIND")
    kinds.required = True
    off = kinds.add_parser("offline", help="Chapter 5: both laws over robots x obstacles",
                           formatter_class=DefaultsHelp)
    off.add_argument("--quick", action="store_true",
                     help="small grid (20 and 100 robots and obstacles, 2 runs, 300 steps)")
    off.add_argument("--runs", type=positive_int, help="runs per cell (default 50)")
    off.add_argument("--robots", type=_counts, help="robot counts (default 20,40,60,80,100)")
    off.add_argument("--obstacles", type=_counts, help="obstacle counts (default 20,...,100)")
    off.add_argument("--steps", type=positive_int, help="permitted steps (default 2000)")
    off.add_argument("--laws", default="newtonian,lj", help="laws to run")
    off.add_argument("--safety", choices=["both", "off", "on"], default="both",
                     help="safety zone settings to run")
    off.add_argument("--rules-lj", help="LJ parameter set (default: the shipped default)")
    off.add_argument("--rules-newtonian", help="Newtonian parameter set")
    off.add_argument("--seed", type=int, default=1, help="seed of the environment layouts")
    off.add_argument("--workers", type=positive_int, help="local processes (default: all cores)")
    off.add_argument("--dask", metavar="ADDRESS", help="run the cells on a Dask cluster")
    off.add_argument("--out", type=Path, default=None, help="output directory "
                     "(default runs/experiment-offline-TIME)")
    off.add_argument("--json", action="store_true", help="print the file list as JSON")
    add_artifact_option(off)
    off.set_defaults(func=main_offline)
    from daedalus.cli import (
        experiment_culdesac,
        experiment_maxelbot,
        experiment_online,
        experiment_rooms,
    )

    experiment_online.add_parser(kinds)
    experiment_maxelbot.add_parser(kinds)
    experiment_culdesac.add_parser(kinds)
    experiment_rooms.add_parser(kinds)


def main_offline(args) -> int:
    from agents import params
    from daedalus.cli.common import progress_bar
    from daedalus.cli.study_run import StudyRun
    from observer.experiments.offline import OfflineGrid, run_grid
    from observer.experiments.offline_report import headline_text, write_outputs

    laws = tuple(x.strip() for x in args.laws.split(",") if x.strip())
    bad = [x for x in laws if x not in ("lj", "newtonian")]
    if bad or not laws:
        raise UserError(f"--laws: unknown law(s) {bad}; choose from lj,newtonian")
    rules = {k: v for k, v in (("lj", args.rules_lj), ("newtonian", args.rules_newtonian)) if v}
    for law, name in rules.items():
        params.load(law, name)  # fail now, with the file's name, not inside a worker
    safety = {"both": (False, True), "off": (False,), "on": (True,)}[args.safety]
    over = {k: v for k, v in (("runs", args.runs), ("robots", args.robots),
                              ("obstacles", args.obstacles), ("steps", args.steps)) if v}
    common = dict(laws=laws, safety=safety, seed=args.seed, rules=rules, **over)
    grid = OfflineGrid.quick(**common) if args.quick else OfflineGrid(**common)
    cells = grid.cells()
    tty = sys.stderr.isatty()
    with StudyRun(args, "offline") as run, progress_bar(enabled=tty) as bar:
        task = bar.add_task("Chapter 5 grid", total=len(cells), info="")
        done = [0]

        def progress(row: dict) -> None:
            done[0] += 1
            msg = (f"{row['law']} {'safety ' if row['safety_zone'] else ''}{row['robots']}r "
                   f"{row['obstacles']}o: reach {row['reachability']:.0f}%")
            bar.update(task, advance=1, info=msg)
            if not tty:  # logs and CI: a line per cell, with how far and how long
                run.say(f"cell {done[0]}/{len(cells)} {msg} "
                        f"(about {run.left(done[0], len(cells)):.0f} s left)")

        rows = run_grid(grid, run.evaluator, progress)
    title = (f"Chapter 5 performance study ({'quick' if args.quick else 'full'} grid, "
             f"seed {args.seed})")
    pairs, files, md = write_outputs(run.out, rows, safety, title, run.wall, run.workers)
    result = {"out": str(run.out), "cells": len(rows), "seconds": round(run.wall, 1),
              "files": [str(f) for f in files]}
    return run.finish(result, lambda: f"{headline_text(rows)}\n{len(rows)} cells in "
                                      f"{run.wall:.0f} s; tables in {md}",
                      quick=bool(args.quick), rows=rows, paired=pairs)
