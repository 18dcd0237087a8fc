"""``daedalus experiment rooms``: DAEDALUS in rooms joined by doors (thesis §9.3).

Offline rules vs DAEDALUS vs DAEDALUS + gas in the ``rooms`` scenario, on paired seeds
(:mod:`observer.experiments.rooms`). Writes ``rooms.md`` (survivors, rooms entered,
time to goal, each with its standard error, and the paired differences), ``rooms.csv``
and, with ``--pictures``, one run per curve drawn (``rooms-runs.png``) into ``--out``.
"""

from __future__ import annotations

from pathlib import Path

from daedalus.cli.artifact_opt import add_artifact_option
from daedalus.cli.common import add_robots_option, positive_int
from daedalus.cli.errors import UserError
from observer.experiments.rooms_report import fmt, plot_runs, write_tables


def add_parser(kinds) -> None:
    ro = kinds.add_parser("rooms", help="DAEDALUS in rooms joined by doors: offline rules vs "
                          "DAEDALUS vs DAEDALUS + gas, paired seeds")
    ro.add_argument("--runs", type=positive_int, help="runs per curve (default 100; quick 4)")
    ro.add_argument("--steps", type=positive_int,
                    help="steps allowed (default: the scenario's, 3000; quick 300)")
    add_robots_option(ro, "the scenario's, 60")
    ro.add_argument("--seed", type=int, default=1, help="seed of the environments (default 1)")
    ro.add_argument("--scenario", default="rooms",
                    help="a built-in name or a .toml file with [walls] (default rooms)")
    ro.add_argument("--workers", type=positive_int, help="local processes (default: all cores)")
    ro.add_argument("--quick", action="store_true",
                    help="small version for tests: 4 runs of 300 steps")
    ro.add_argument("--pictures", action="store_true",
                    help="also draw the first seed's run of every curve (rooms-runs.png)")
    ro.add_argument("--out", type=Path,
                    help="output directory (default runs/experiment-rooms-TIME)")
    ro.add_argument("--json", action="store_true", help="print the results as JSON")
    add_artifact_option(ro)
    ro.set_defaults(func=main)


def main(args) -> int:
    from daedalus.cli.study_run import StudyRun
    from observer.experiments.rooms import CURVES, run_rooms, setup
    from world.scenario import ScenarioError

    runs = args.runs or (4 if args.quick else 100)
    steps = args.steps or (300 if args.quick else None)
    try:
        sc, _ = setup(CURVES[0], args.scenario, steps, args.robots)
        from world.generator import generate

        generate(sc, args.seed)  # an impossible start or goal: one line, before the pool
    except ScenarioError as exc:
        raise UserError(str(exc)) from None
    if not sc.walls_segments and not sc.walls_map:
        raise UserError(f"{sc.source}: the rooms experiment needs a world with [walls]")
    with StudyRun(args, "rooms") as run:
        run.say(f"rooms: {len(CURVES)} curves x {runs} runs x {sc.world_steps} steps, "
                f"{sc.robots_count} robots ({run.workers} worker(s)) ...")
        rows = run_rooms(runs, args.seed, run.evaluator, steps, args.robots, args.scenario,
                         lambda line: run.say(f"  {line}"))
    for row in rows:
        run.say(f"  {row['label']}: survivors {fmt(row['survivors'], row['se'], '.2f')}, "
                f"{row['seconds']:.0f} s")
    files = []
    if args.pictures:
        run.say("  drawing one run per curve ...")
        files.append(str(plot_runs(CURVES, args.seed, run.out / "rooms-runs.png", steps,
                                   args.robots, args.scenario)))
    result = {"out": str(run.out), "runs": runs, "seed": args.seed, "scenario": args.scenario,
              "steps": sc.world_steps, "robots": sc.robots_count,
              "walls": len(sc.walls_segments), "obstacles": sc.obstacles_count,
              "seconds": round(run.wall, 1), "files": files, "curves": rows}
    md, table = write_tables(run.out, rows, result)
    files += [str(md), str(table)]
    return run.finish(result, lambda: f"{len(rows)} curves in {run.wall:.0f} s; table in {md}",
                      quick=bool(args.quick))
