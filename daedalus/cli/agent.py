"""``daedalus agent``: one robot as an independent process."""

from __future__ import annotations

import argparse
import logging
import os

from agents.protocol import keys
from agents.protocol.transport import add_zenoh_arguments, check_endpoint
from daedalus.cli.common import non_negative_int
from daedalus.cli.errors import UserError
from daedalus.cli.security_opts import add_client_security, zenoh_kwargs


def add_parser(sub) -> None:
    p = sub.add_parser("agent", help="run one robot (an agent process), or several in one "
                                     "process (--ids), against a world")
    who = p.add_mutually_exclusive_group(required=True)
    who.add_argument("--id", type=non_negative_int, help="robot id")
    who.add_argument("--ids", default=None,
                     help="several robots in this process (a host), e.g. 0-99: one Zenoh "
                          "session, each robot its own join, state, checkpoint and token")
    p.add_argument("--host", default=None,
                   help="with --ids: the host's name in its keys (default h<first>-<last>; "
                        "under access control, the name the ACL grants)")
    p.add_argument("--checkpoint-dir", default=None,
                   help="with --ids: each robot keeps its state in agent-<id>.ckpt here")
    p.add_argument("--tick-thread", choices=["callback", "asyncio"], default="callback",
                   help="where the tick runs: on the Zenoh callback thread (default) or on "
                        "the asyncio loop; a hardware body always uses the loop")
    p.add_argument("--tick-kernel", choices=["auto", "compiled", "python"], default="auto",
                   help="the plain tick (no learner, a plane robot): the compiled library "
                        "(agents.tick_native), built on a thread first if this machine has "
                        "none, the ticks meanwhile in Python (auto, default); built before "
                        "joining (compiled); or always Python (python). The same command "
                        "bit for bit")
    p.add_argument("--run", default=None,
                   help="run name (default: the only world's on the router; none or several "
                        "is an error naming the runs there)")
    p.add_argument("--body", choices=["sim", "maxelbot"], default="sim",
                   help="sim: the world integrates; maxelbot: boards over --port")
    p.add_argument("--port", default=None,
                   help="Maxelbot boards: serial:/dev/ttyUSB0 or "
                        "i2c:/dev/i2c-1?motor=0x10&oam=0x20")
    p.add_argument("--noop", action="store_true", help="answer zero commands (benchmark floor)")
    p.add_argument("--checkpoint", default=None, help="file for this agent's own state")
    p.add_argument("--join-timeout", type=float, default=15.0,
                   help="seconds to find the world, then exit 2 naming the runs seen (a "
                        "world found but slow to answer gets at least 60 s); default 15")
    p.add_argument("--parent-pid", type=int, default=None, help=argparse.SUPPRESS)
    p.add_argument("--nice", type=int, default=0,
                   help="lower this process's CPU priority by this much (default 0, as the "
                        "launcher: nicing agents below the world measured slower, "
                        "docs/distributed.md)")
    p.add_argument("--log-level", default="WARNING", help="DEBUG, INFO, WARNING, ERROR")
    add_zenoh_arguments(p)
    add_client_security(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from agents.process import Agent

    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(name)s %(message)s")
    if args.nice:
        try:
            os.nice(args.nice)
        except OSError:
            pass
    if args.ids is not None:
        login = None  # the host's user: known once its ids are parsed (_host)
    else:
        login = _login(args, f"agent-{args.id}")
    connect = args.connect or "tcp/127.0.0.1:7447"
    try:
        check_endpoint(connect)
        if args.run is not None:
            keys.check_run(args.run)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if args.join_timeout <= 0:
        raise UserError("--join-timeout must be positive")
    if args.ids is not None:
        return _host(args, connect)
    if args.host or args.checkpoint_dir:
        raise UserError("--host and --checkpoint-dir go with --ids (use --checkpoint with --id)")
    body = None
    if args.body == "maxelbot":
        if not args.port:
            raise UserError("--body maxelbot needs --port (serial:/dev/... or i2c:/dev/...)")
        from firmware_bridge.maxelbot import open_body
        from firmware_bridge.transport import TransportError

        try:
            body = open_body(args.port)
        except (TransportError, ValueError) as exc:  # a missing package, device or bad URL
            raise UserError(f"--port {args.port}: {exc}") from None
    agent = Agent(args.run, args.id, connect, body=body, noop=args.noop,
                  checkpoint=args.checkpoint, join_timeout=args.join_timeout,
                  parent_pid=args.parent_pid, tick_thread=args.tick_thread,
                  tick_kernel=args.tick_kernel, zenoh_kwargs=login)
    code = agent.run_sync()
    if code == 2:  # no world to join, or none reachable: the user's to fix
        raise UserError(agent.exit_reason)
    return code


def _host(args, connect: str) -> int:
    """Robots ``--ids`` in this one process (``agents.host``)."""
    from agents.host import Host, host_name
    from daedalus.launcher import parse_ids

    if args.body != "sim":
        raise UserError("--ids runs simulated robots; a hardware body runs alone (--id)")
    if args.checkpoint:
        raise UserError("--ids keeps one checkpoint per robot: use --checkpoint-dir")
    try:
        ids = parse_ids(args.ids)
        if args.host is not None:
            keys.check_host(args.host)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    login = _login(args, args.host or host_name(ids))
    connect = args.connect or connect
    host = Host(args.run, ids, connect, name=args.host, noop=args.noop,
                checkpoint_dir=args.checkpoint_dir, join_timeout=args.join_timeout,
                parent_pid=args.parent_pid, tick_thread=args.tick_thread,
                zenoh_kwargs=login)
    code = host.run_sync()
    if code == 2:
        raise UserError(host.exit_reason)
    return code


def _login(args, user: str) -> dict:
    """Zenoh keyword arguments of this agent process: from ``--credentials DIR`` (its
    own user's password, the run, the endpoint, the CA), else the Zenoh options."""
    kw = zenoh_kwargs(args)
    if args.credentials:
        from daedalus.cli.security_opts import load_credentials
        from daedalus.security.files import CredentialsError

        creds = load_credentials(args.credentials)
        try:
            kw.update(creds.client_kwargs(args.user or user))
        except CredentialsError as exc:
            raise UserError(str(exc)) from None
        args.run = args.run or creds.run
        args.connect = args.connect or creds.endpoint
    return kw
