"""``daedalus agent``: one robot as an independent process."""

from __future__ import annotations

import argparse
import logging
import os

from agents.protocol.transport import add_zenoh_arguments, check_endpoint
from daedalus.cli.common import non_negative_int


def add_parser(sub) -> None:
    p = sub.add_parser("agent", help="run one robot (an agent process) against a world")
    p.add_argument("--id", type=non_negative_int, required=True, help="robot id")
    p.add_argument("--run", default="default", help="run name (key expressions)")
    p.add_argument("--body", choices=["sim", "maxelbot"], default="sim",
                   help="sim: the world integrates; maxelbot: boards over --port")
    p.add_argument("--port", default=None,
                   help="Maxelbot boards: serial:/dev/ttyUSB0 or "
                        "i2c:/dev/i2c-1?motor=0x10&oam=0x20")
    p.add_argument("--noop", action="store_true", help="answer zero commands (benchmark floor)")
    p.add_argument("--checkpoint", default=None, help="file for this agent's own state")
    p.add_argument("--join-timeout", type=float, default=60.0, help="seconds to find a world")
    p.add_argument("--parent-pid", type=int, default=None, help=argparse.SUPPRESS)
    p.add_argument("--nice", type=int, default=0,
                   help="lower this process's CPU priority (the launcher uses 10 so the "
                        "lockstep world, the serial bottleneck, is never preempted by agents)")
    p.add_argument("--log-level", default="WARNING", help="DEBUG, INFO, WARNING, ERROR")
    add_zenoh_arguments(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from agents.process import Agent
    from daedalus.cli.main import UserError

    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(name)s %(message)s")
    if args.nice:
        try:
            os.nice(args.nice)
        except OSError:
            pass
    connect = args.connect or "tcp/127.0.0.1:7447"
    try:
        check_endpoint(connect)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    body = None
    if args.body == "maxelbot":
        if not args.port:
            raise UserError("--body maxelbot needs --port (serial:/dev/... or i2c:/dev/...)")
        from firmware_bridge.maxelbot import open_body

        body = open_body(args.port)
    agent = Agent(args.run, args.id, connect, body=body, noop=args.noop,
                  checkpoint=args.checkpoint, join_timeout=args.join_timeout,
                  parent_pid=args.parent_pid,
                  zenoh_kwargs=_zenoh_kwargs(args))
    return agent.run_sync()


def _zenoh_kwargs(args) -> dict:
    kw = {}
    if getattr(args, "zenoh_config", None):
        kw["config_file"] = args.zenoh_config
    if getattr(args, "user", None):
        kw["user"] = args.user
        kw["password"] = args.password
    return kw
