"""Options and setup shared by ``daedalus world`` and ``daedalus run``."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from daedalus.cli.common import non_negative_int, positive_int


def add_world_options(p: argparse.ArgumentParser, *, default_scenario: str) -> None:
    p.add_argument("--scenario", default=default_scenario,
                   help=f"built-in scenario or .toml file (default: {default_scenario})")
    p.add_argument("--seed", type=int, default=1,
                   help="run seed; the world is run 0 of `daedalus batch --seed` with it")
    p.add_argument("--steps", type=positive_int, default=None, help="steps allowed per stage")
    p.add_argument("--law", choices=["lj", "newtonian"], default=None, help="force law")
    p.add_argument("--rules", default=None, help="parameter set name or JSON file")
    p.add_argument("--obstacles", type=non_negative_int, default=None, help="obstacles per stage")
    p.add_argument("--run", default=None, help="run name used in key expressions")
    p.add_argument("--run-dir", default=None, help="directory for the record and summary")
    p.add_argument("--deadline", type=float, default=2.0,
                   help="lockstep: seconds a tick waits for stragglers before they coast")
    p.add_argument("--rate", type=float, default=None,
                   help="real-time mode: ticks per second regardless of stragglers")
    p.add_argument("--max-ticks", type=positive_int, default=None, help="stop after this many ticks")
    p.add_argument("--join-timeout", type=float, default=90.0,
                   help="seconds to wait for the agents before tick 0")


def scenario_of(args, robots: int | None):
    from world import scenario

    over = {}
    for opt, key in [("law", "controller_law"), ("rules", "controller_rules"),
                     ("obstacles", "obstacles_count"), ("steps", "world_steps")]:
        v = getattr(args, opt, None)
        if v is not None:
            over[key] = v
    if robots is not None:
        over["robots_count"] = robots
    return scenario.load(args.scenario, **over)


def make_run_dir(args, sc) -> Path:
    if args.run_dir:
        d = Path(args.run_dir)
    else:
        d = Path("runs") / f"{time.strftime('%Y%m%d-%H%M%S')}-{sc.world_name}-s{args.seed}"
    d.mkdir(parents=True, exist_ok=True)
    return d


def world_options(args, sc, *, listen=None, connect=None, expected: int, run_dir: Path | None,
                  bare: bool = False, zenoh_kwargs=None):
    from agents import params
    from observer.batch import env_seeds
    from world.process import WorldOptions

    rules = params.load(sc.controller_law, sc.controller_rules)
    if args.deadline <= 0 or (args.rate is not None and args.rate <= 0):
        from daedalus.cli.main import UserError

        raise UserError("--deadline and --rate must be positive")
    return WorldOptions(
        scenario=sc, run=args.run or f"s{args.seed}", seed=env_seeds(args.seed, 1)[0],
        rules=np.broadcast_to(rules, (sc.robots_count, rules.size)).copy(), listen=listen,
        connect=connect, expected=expected, join_timeout=args.join_timeout,
        deadline=args.deadline, rate=args.rate, max_ticks=args.max_ticks, run_dir=run_dir,
        bare=bare, zenoh_kwargs=zenoh_kwargs or {},
    )


def summary_of(run_dir: Path, stats, extra: dict | None = None) -> dict:
    """Final metrics of a run, computed from its record (the same code as batch)."""
    from observer.metrics import from_record
    from world.record import read

    rec = read(run_dir)
    m = from_record(rec)
    out = {
        "collisions": m.collisions, "connectivity": m.connectivity,
        "reachability": m.reachability, "time_to_goal": m.time_to_goal, "ticks": m.ticks,
        "agents_alive": int(rec.end["agents_alive"]) if rec.end else None,
        "invalid_messages": stats.invalid_total, "invalid_by_reason": dict(stats.invalid),
        "survivors": m.survivors, "damaged_survivors": m.damaged_survivors,
        "joins": stats.joins, "rejoins": stats.rejoins, "deaths": stats.deaths,
        "coasted": stats.coasted, "late_actions": stats.late, "state": stats.state,
        "record_torn": rec.torn, "run_dir": str(run_dir),
        "world_ticks": stats.ticks, "mean_ticks_per_s": round(stats.mean_tick_rate, 1),
    }
    if extra:
        out.update(extra)
    return out
