"""``daedalus world``: the world process (physics + radio) with an embedded router."""

from __future__ import annotations

import asyncio
import json
import logging
import sys
from dataclasses import replace

from agents.protocol.transport import add_zenoh_arguments, check_endpoint, port_free
from daedalus import run_registry
from daedalus.cli.common import (
    add_robots_option,
    non_negative_int,
    positive_int,
    print_json,
    security_words,
)
from daedalus.cli.errors import UserError
from daedalus.cli.security_opts import add_world_security, resumed_security, secure_world
from daedalus.cli.worldopts import (
    add_world_options,
    check_world_args,
    learner_setup,
    log_into,
    make_run_dir,
    scenario_of,
    summary_of,
    world_options,
)
from world.options import OPEN_WARNING


def add_parser(sub) -> None:
    p = sub.add_parser("world", help="run the world process (embeds a Zenoh router)")
    # The same defaults as daedalus run: the README calls them the same pieces.
    add_world_options(p, default_scenario="corridor", learner_default="receive")
    p.add_argument("--agents", type=non_negative_int, default=None,
                   help="agents to wait for before tick 0 (default: the scenario's robots)")
    add_robots_option(p, "the scenario's")
    p.add_argument("--bare", action="store_true", help="benchmark floor: no physics, no mind")
    p.add_argument("--per-process", type=positive_int, default=None, metavar="K",
                   help="robots will come in hosts of K (daedalus launch --per-process K): a "
                        "login for each host h<first>-<last> in the run's credentials")
    p.add_argument("--host-group", action="append", default=[], metavar="[NAME=]IDS",
                   help="robots that will run in one process (daedalus agent --ids): one "
                        "login for them, named NAME or h<first>-<last>; repeatable")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--resume", default=None, metavar="RUN_DIR",
                   help="continue a killed world from the checkpoint in RUN_DIR (its own "
                        "scenario, seed and options; only the endpoints come from here)")
    p.add_argument("--log-level", default="INFO")
    add_zenoh_arguments(p, router=True)
    add_world_security(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from daedalus.cli.security_opts import zenoh_kwargs
    from world.process import World

    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(name)s %(message)s")
    check_world_args(args)  # before a run directory exists
    sc = scenario_of(args, args.robots)
    listen = None if args.connect else (args.listen or "tcp/127.0.0.1:7447")
    try:
        for ep in (listen, args.connect):
            if ep:
                check_endpoint(ep)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if listen and not port_free(listen):
        hint = ("pick another port with --listen tcp/127.0.0.1:PORT" if args.listen else
                "pass --listen tcp/127.0.0.1:PORT with a free port")
        raise UserError(f"{listen} is in use (another world or router?): {hint}")
    if args.resume:
        from world.checkpoint import CheckpointError, options

        try:
            opts = options(args.resume, listen, args.connect, zenoh_kwargs(args))
        except (CheckpointError, ValueError) as exc:
            raise UserError(str(exc)) from None
        run_dir = opts.run_dir
        log_into(run_dir)
        listen, kw, creds, security = (
            resumed_security(run_dir, listen) if not (args.connect or args.zenoh_config)
            else (listen, opts.zenoh_kwargs, None, "as configured"))
    else:
        learner_setup(args, sc)  # bad options fail before a run directory exists
        run_dir = make_run_dir(args, sc)
        log_into(run_dir)
        expected = sc.robots_count if args.agents is None else args.agents
        opts = world_options(args, sc, listen=listen, connect=args.connect, expected=expected,
                             run_dir=run_dir, bare=args.bare, zenoh_kwargs=zenoh_kwargs(args))
        listen, kw, creds, security = secure_world(args, opts.run, run_dir, range(sc.robots_count),
                                                   listen)
    opts = replace(opts, listen=listen, zenoh_kwargs=kw, security=security,
                   sessions=_sessions(args, opts.scenario.robots_count))
    (run_dir / "config.json").write_text(json.dumps(
        {"run": opts.run, "listen": listen or args.connect, "security": security,
         "seed": opts.seed, "agents": opts.expected}, indent=2))
    world = World(opts)
    # By hand, the run name, endpoint and credentials are what agents need: say them.
    print(f"run {opts.run}: world on {listen or args.connect}, waiting for {opts.expected} "
          f"agents; {_security_line(security, creds)}", file=sys.stderr, flush=True)
    entry = run_registry.register(opts.run, run_dir, listen or args.connect, security)
    try:
        stats = asyncio.run(world.run_async())
    finally:
        run_registry.unregister(entry)
    summary = summary_of(run_dir, stats, {"security": security})
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    if args.json:
        print_json(summary)
    else:
        print(f"run {opts.run}: {stats.state} after {stats.ticks} ticks; record in {run_dir}")
    return 0


def _sessions(args, robots: int) -> int:
    """Zenoh sessions the router's receive runtime is sized for: one per agent process
    (hosts of ``--per-process K``, each ``--host-group`` one), plus observers; 0 (one per
    robot) when neither is given. A router sized for 10,000 sessions runs 10,000 receive
    workers and spends its time among them."""
    from daedalus.cli.security_opts import host_groups

    if getattr(args, "per_process", None):
        return -(-robots // args.per_process) + 8
    groups = host_groups(args.host_group or [])
    if not groups:
        return 0
    grouped = len({k for ids in groups.values() for k in ids})
    return len(groups) + max(robots - grouped, 0) + 8


def _security_line(security: str, creds) -> str:
    if security == "open":
        return f"WARNING: {OPEN_WARNING}"
    if creds is None:
        return f"security: {security_words(security)}"
    return (f"{security_words(security)}; credentials in {creds.dir} (agents: daedalus "
            f"agent --credentials {creds.dir} ...; another host: daedalus credentials export)")
