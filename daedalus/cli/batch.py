"""``daedalus batch``: many runs of one scenario on the batch engine, with metrics."""

from __future__ import annotations

import sys

from daedalus.cli.common import (
    DefaultsHelp,
    add_scenario_options,
    positive_int,
    print_json,
    progress_bar,
    rules_for,
    scenario_from_args,
)


def add_parser(sub) -> None:
    p = sub.add_parser("batch", help="run N environments on the batch engine and print metrics",
                       formatter_class=DefaultsHelp)
    add_scenario_options(p)
    p.add_argument("--runs", type=positive_int, default=50, help="independent runs")
    p.add_argument("--seed", type=int, default=None,
                   help="run seed, runs derive theirs from it (default: the scenario's [world] "
                        "seed; --seed wins)")
    p.add_argument("--batch", type=positive_int, default=50, help="environments per engine batch")
    p.add_argument("--mode", choices=["kernel", "reference"], default=None,
                   help="compiled kernel or the plain numpy reference path (default: the "
                        "kernel when the law has one)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=main)


def main(args) -> int:
    from observer.batch import run_batch
    from observer.metrics import aggregate

    sc = scenario_from_args(args)  # --seed, when given, is the scenario's world_seed
    args.seed = sc.world_seed
    rules = rules_for(sc)
    total = args.runs * sc.world_steps * sc.world_stages
    with progress_bar(enabled=sys.stderr.isatty()) as bar:
        # the total is every run's permitted steps: a corridor run that ends early (all
        # arrived, nobody left) skips the rest, so the bar may jump to its end
        task = bar.add_task(f"{sc.world_name} {sc.controller_law}", total=total,
                            info="env-steps")

        def tick(k: int) -> None:
            bar.update(task, advance=k)

        runs = run_batch(sc, rules, args.runs, args.seed, batch=args.batch, mode=args.mode,
                         progress=tick)
        bar.update(task, completed=total)
    agg = aggregate(runs)
    if args.json:
        ttg = agg["time_to_goal"]
        print_json({
            "collisions": agg["collisions"]["mean"],
            "connectivity": agg["connectivity"]["mean"],
            "reachability": agg["reachability"]["mean"],
            "time_to_goal": None if ttg is None else ttg["mean"],
            "runs": agg["runs"],
            "time_to_goal_runs": agg["time_to_goal_runs"],
            "spread": {k: agg[k] for k in ("collisions", "connectivity", "reachability",
                                           "time_to_goal")},
            "scenario": sc.world_name, "law": sc.controller_law, "robots": sc.robots_count,
            "obstacles": sc.obstacles_count, "seed": args.seed,
        })
        return 0
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"{sc.world_name}: {sc.robots_count} robots, {sc.obstacles_count} obstacles, "
                    f"{sc.controller_law}, {agg['runs']} runs, seed {args.seed}")
    for col in ("metric", "mean", "std", "min", "max"):
        t.add_column(col, justify="right" if col != "metric" else "left")
    for name, unit in (("collisions", "robots"), ("connectivity", "robots"),
                       ("reachability", "%"), ("time_to_goal", "steps")):
        s = agg[name]
        if s is None:
            t.add_row(f"{name} ({unit})", "-", "", "", "")
            continue
        t.add_row(f"{name} ({unit})", f"{s['mean']:.1f}", f"{s['std']:.1f}", f"{s['min']:.0f}",
                  f"{s['max']:.0f}")
    Console().print(t)
    print(f"time to goal reached (80% at goal) in {agg['time_to_goal_runs']} of {agg['runs']} runs")
    return 0
