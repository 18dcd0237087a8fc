"""``daedalus launch``: one OS process per agent on this machine."""

from __future__ import annotations

import asyncio
import signal
import sys
from pathlib import Path

from agents.protocol.transport import add_zenoh_arguments, check_endpoint


def add_parser(sub) -> None:
    p = sub.add_parser("launch", help="start agent processes on this machine")
    p.add_argument("--agents", required=True, help="ids, e.g. 0-59 or 30-59,70")
    p.add_argument("--run", default="default", help="run name")
    p.add_argument("--log-dir", default=None, help="one log file per agent")
    p.add_argument("--checkpoint-dir", default=None, help="each agent keeps its state here")
    p.add_argument("--noop", action="store_true", help="no-op agents (benchmark floor)")
    add_zenoh_arguments(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from daedalus.cli.main import UserError
    from daedalus.launcher import parse_ids

    try:
        ids = parse_ids(args.agents)
        connect = check_endpoint(args.connect or "tcp/127.0.0.1:7447")
    except ValueError as exc:
        raise UserError(str(exc)) from None
    extra = ["--noop"] if args.noop else []
    if args.zenoh_config:
        extra += ["--zenoh-config", args.zenoh_config]
    per_user = bool(args.user) and "{id}" in args.user
    if args.user and not per_user:
        extra += ["--user", args.user, "--password", args.password or ""]
    root = Path(args.checkpoint_dir) if args.checkpoint_dir else None

    def per_agent(k: int) -> list[str]:
        """Per-agent options: its own user (``--user agent-{id}``: each agent its own
        identity, so the router's ACL holds it to its own keys; the password comes from
        DAEDALUS_ZENOH_PASSWORD_AGENT_<ID> or DAEDALUS_ZENOH_PASSWORD) and checkpoint file."""
        out = []
        if per_user:
            out += ["--user", args.user.replace("{id}", str(k))]
        if root is not None:
            out += ["--checkpoint", str(root / f"agent-{k}.ckpt")]
        return out

    return asyncio.run(_launch(ids, connect, args.run, extra, per_agent,
                               Path(args.log_dir) if args.log_dir else None))


async def _launch(ids, connect, run, extra, per_agent, log_dir) -> int:
    from daedalus.launcher import Launcher

    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    codes: dict[int, int] = {}

    def on_exit(k: int, code: int) -> None:
        codes[k] = code
        print(f"agent {k} exited with {code}", file=sys.stderr, flush=True)

    la = Launcher(ids, connect, run, extra=extra, log_dir=log_dir, on_exit=on_exit,
                  per_agent_extra=per_agent)
    await la.start()
    print(f"started {len(ids)} agents for run {run!r} on {connect}", file=sys.stderr, flush=True)
    waiter = asyncio.ensure_future(la.wait())
    stopper = asyncio.ensure_future(stop.wait())
    await asyncio.wait({waiter, stopper}, return_when=asyncio.FIRST_COMPLETED)
    if stop.is_set():
        print("stopping agents", file=sys.stderr, flush=True)
        await la.stop()
    waiter.cancel()
    stopper.cancel()
    failed = [k for k, c in codes.items() if c not in (0, -signal.SIGTERM)]
    print(f"{len(codes)} agents exited; {len(failed)} failed", file=sys.stderr)
    return 1 if failed else 0
