"""``daedalus world``: the world process (physics + radio) with an embedded router."""

from __future__ import annotations

import asyncio
import logging
import sys

from agents.protocol.transport import add_zenoh_arguments, check_endpoint, port_free
from daedalus.cli.common import print_json
from daedalus.cli.worldopts import (
    add_world_options,
    learner_setup,
    make_run_dir,
    scenario_of,
    summary_of,
    world_options,
)


def add_parser(sub) -> None:
    p = sub.add_parser("world", help="run the world process (embeds a Zenoh router)")
    add_world_options(p, default_scenario="corridor")
    p.add_argument("--agents", type=int, default=None,
                   help="agents to wait for before tick 0 (default: the scenario's robots)")
    p.add_argument("--robots", type=int, default=None, help="robots in the world")
    p.add_argument("--bare", action="store_true", help="benchmark floor: no physics, no mind")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--resume", default=None, metavar="RUN_DIR",
                   help="continue a killed world from the checkpoint in RUN_DIR (its own "
                        "scenario, seed and options; only the endpoints come from here)")
    p.add_argument("--log-level", default="INFO")
    add_zenoh_arguments(p, router=True)
    p.set_defaults(func=main)


def main(args) -> int:
    from daedalus.cli.agent import _zenoh_kwargs
    from daedalus.cli.main import UserError
    from world.process import World

    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(name)s %(message)s")
    sc = scenario_of(args, args.robots)
    listen = None if args.connect else (args.listen or "tcp/127.0.0.1:7447")
    try:
        for ep in (listen, args.connect):
            if ep:
                check_endpoint(ep)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if listen and not port_free(listen):
        raise UserError(f"{listen} is in use (another world or router?); pass --listen")
    if args.resume:
        from world.checkpoint import CheckpointError, options

        try:
            opts = options(args.resume, listen, args.connect, _zenoh_kwargs(args))
        except (CheckpointError, ValueError) as exc:
            raise UserError(str(exc)) from None
        run_dir = opts.run_dir
    else:
        learner_setup(args, sc)  # bad options fail before a run directory exists
        run_dir = make_run_dir(args, sc)
        expected = sc.robots_count if args.agents is None else args.agents
        opts = world_options(args, sc, listen=listen, connect=args.connect, expected=expected,
                             run_dir=run_dir, bare=args.bare, zenoh_kwargs=_zenoh_kwargs(args))
    world = World(opts)
    # By hand, the run name and endpoint are what agents need: say them up front.
    print(f"run {opts.run}: world on {listen or args.connect}, waiting for {opts.expected} "
          "agents", file=sys.stderr, flush=True)
    stats = asyncio.run(world.run_async())
    summary = summary_of(run_dir, stats)
    (run_dir / "summary.json").write_text(__import__("json").dumps(summary, indent=2))
    if args.json:
        print_json(summary)
    else:
        print(f"run {opts.run}: {stats.state} after {stats.ticks} ticks; record in {run_dir}")
    return 0
