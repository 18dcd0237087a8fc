"""``daedalus launch``: agent processes on this machine, one per robot or one per K
robots (``--per-process K``)."""

from __future__ import annotations

import asyncio
import signal
import sys
from pathlib import Path

from agents.protocol.transport import add_zenoh_arguments, check_endpoint
from daedalus.cli.common import positive_int
from daedalus.cli.errors import UserError
from daedalus.cli.security_opts import add_client_security, load_credentials


def add_parser(sub) -> None:
    p = sub.add_parser("launch", help="start agent processes on this machine")
    p.add_argument("--agents", required=True, help="ids, e.g. 0-59 or 30-59,70")
    p.add_argument("--run", default=None,
                   help="run name (default: the only world's on the router; none or several "
                        "is an error naming the runs there)")
    p.add_argument("--join-timeout", type=float, default=15.0,
                   help="seconds to find the world (for the launcher and each agent), then "
                        "fail naming the runs seen; default 15")
    p.add_argument("--log-dir", default=None,
                   help="one log file per agent (default: RUN_DIR/agents when --credentials "
                        "is a run directory's, else launch-logs/RUN)")
    p.add_argument("--checkpoint-dir", default=None, help="each agent keeps its state here")
    p.add_argument("--noop", action="store_true", help="no-op agents (benchmark floor)")
    p.add_argument("--per-process", type=positive_int, default=1, metavar="K",
                   help="robots per OS process (default 1); K > 1 runs hosts sharing one "
                        "Zenoh session, named h<first>-<last> (a --user with {id} gets that "
                        "name; docs/security.md)")
    p.add_argument("--tick-thread", choices=["callback", "asyncio"], default="callback",
                   help="where each agent's tick runs (daedalus agent --tick-thread)")
    add_zenoh_arguments(p)
    add_client_security(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from agents.protocol import keys
    from daedalus.launcher import parse_ids

    creds = load_credentials(args.credentials) if args.credentials else None
    if creds is not None:
        if args.user or args.password:
            raise UserError("--credentials gives each agent its own user: drop --user/--password")
        args.run = args.run or creds.run
        args.connect = args.connect or creds.endpoint
    try:
        ids = parse_ids(args.agents)
        connect = check_endpoint(args.connect or "tcp/127.0.0.1:7447")
        if args.run is not None:
            keys.check_run(args.run)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if args.join_timeout <= 0:
        raise UserError("--join-timeout must be positive")
    extra = ["--join-timeout", f"{args.join_timeout:g}", "--tick-thread", args.tick_thread]
    if args.noop:
        extra.append("--noop")
    if args.zenoh_config:
        extra += ["--zenoh-config", args.zenoh_config]
    if args.tls_ca and creds is None:
        extra += ["--tls-ca", args.tls_ca]
    per_user = bool(args.user) and "{id}" in args.user
    if args.user and not per_user:
        extra += ["--user", args.user, "--password", args.password or ""]
    if per_user and args.run is None:
        raise UserError("--user with {id} needs --run (under access control the runs of a "
                        "router cannot be listed)")
    root = Path(args.checkpoint_dir) if args.checkpoint_dir else None

    def per_agent(k: int) -> list[str]:
        """Per-agent options: its own user (``--user agent-{id}``: each agent its own
        identity, so the router's ACL holds it to its own keys; the password comes from
        DAEDALUS_ZENOH_PASSWORD_AGENT_<ID> or DAEDALUS_ZENOH_PASSWORD) and checkpoint file."""
        out = []
        if args.per_process > 1:
            from agents.host import host_name
            from daedalus.launcher import chunks

            group = next(g for g in chunks(ids, args.per_process) if g[0] == k)
            if per_user:  # the host's name in its keys is its user: the ACL's group name
                user = args.user.replace("{id}", host_name(group))
                out += ["--user", user, "--host", user]
            if root is not None:
                out += ["--checkpoint-dir", str(root)]
            return out
        if per_user:
            out += ["--user", args.user.replace("{id}", str(k))]
        if root is not None:
            out += ["--checkpoint", str(root / f"agent-{k}.ckpt")]
        return out

    run = args.run
    if run is None:
        run = asyncio.run(_find_run(connect, args))
    if creds is not None:
        _check_login(creds, connect, ids, args.per_process)
    log_dir = Path(args.log_dir) if args.log_dir else default_log_dir(creds, run)
    print(f"agent logs in {log_dir}", file=sys.stderr, flush=True)
    return asyncio.run(_launch(ids, connect, run, extra, per_agent, log_dir, args.per_process,
                               creds))


def default_log_dir(creds, run: str) -> Path:
    """Where the agents' logs go by default: the run directory's ``agents/`` when the
    credentials are a run directory's (it holds config.json), else launch-logs/RUN."""
    if creds is not None and (Path(creds.dir).parent / "config.json").is_file():
        return Path(creds.dir).parent / "agents"
    return Path("launch-logs") / run


def _check_login(creds, connect: str, ids: list[int], per_process: int) -> None:
    """Log in once as the first process's user before starting any agent: wrong
    credentials (another run's, a router that is not this run's) are one line here,
    not one failure per agent."""
    import zenoh

    from agents.discovery import zenoh_error
    from agents.protocol.transport import zenoh_config
    from daedalus.launcher import Launcher
    from daedalus.security.files import CredentialsError

    try:
        user = Launcher(ids, connect, creds.run, per_process=per_process,
                        credentials=creds).user_of(ids[0])
        cfg = zenoh_config("client", connect=[connect], **creds.client_kwargs(user))
    except (CredentialsError, ValueError) as exc:
        raise UserError(str(exc)) from None
    try:
        zenoh.open(cfg).close()
    except Exception as exc:  # ZError: unreachable, or the login refused
        raise UserError(f"the router at {connect} refused {user}'s login from "
                        f"{creds.dir} ({zenoh_error(exc)}): unreachable, or credentials of "
                        "another run") from None


async def _find_run(connect: str, args) -> str:
    """The only world's run, found once here rather than by every agent: one clear
    line when there is none or several, before any agent starts."""
    import zenoh

    from agents.discovery import NoWorld, find_run, zenoh_error
    from agents.protocol.transport import zenoh_config
    from daedalus.cli.security_opts import zenoh_kwargs

    loop = asyncio.get_running_loop()
    try:
        cfg = zenoh_config("client", connect=[connect], **zenoh_kwargs(args))
        session = await loop.run_in_executor(None, zenoh.open, cfg)
    except Exception as exc:  # zenoh raises ZError for unreachable routers
        why = "" if args.user else (" (no credentials given: a secured run refuses a login "
                                    "without them; pass --credentials DIR)")
        raise UserError(f"cannot connect to {connect}: {zenoh_error(exc)}{why}") from None
    never = loop.create_future()  # Ctrl-C raises KeyboardInterrupt (exit 130)
    try:
        run = await find_run(session, loop, connect, args.join_timeout, never)
    except NoWorld as exc:
        raise UserError(str(exc)) from None
    finally:
        never.cancel()
        # Closed before any agent starts: each opens a session of its own.
        await loop.run_in_executor(None, session.close)
    print(f"the only world on {connect} runs {run!r}", file=sys.stderr, flush=True)
    return run


async def _launch(ids, connect, run, extra, per_agent, log_dir, per_process=1,
                  creds=None) -> int:
    from daedalus.launcher import Launcher, ids_text

    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    codes: dict[int, int] = {}

    def on_exit(k: int, code: int) -> None:
        codes[k] = code
        reason = la.procs[k].reason if code not in (0, -signal.SIGTERM) else ""
        who = f"agent {k}" if per_process == 1 else f"host of agents {ids_text(la.procs[k].ids)}"
        print(f"{who} exited with {code}" + (f": {reason}" if reason else ""),
              file=sys.stderr, flush=True)

    from daedalus.security.files import CredentialsError

    try:
        la = Launcher(ids, connect, run, extra=extra, log_dir=log_dir, on_exit=on_exit,
                      per_agent_extra=per_agent, per_process=per_process, credentials=creds)
    except CredentialsError as exc:
        raise UserError(str(exc)) from None
    await la.start()
    print(f"started {len(ids)} agents in {len(la.groups)} processes for run {run!r} on "
          f"{connect}", file=sys.stderr, flush=True)
    waiter = asyncio.ensure_future(la.wait())
    stopper = asyncio.ensure_future(stop.wait())
    await asyncio.wait({waiter, stopper}, return_when=asyncio.FIRST_COMPLETED)
    if stop.is_set():
        print("stopping agents", file=sys.stderr, flush=True)
        await la.stop()
    waiter.cancel()
    stopper.cancel()
    failed = [k for k, c in codes.items() if c not in (0, -signal.SIGTERM)]
    print(f"{len(codes)} agent processes exited; {len(failed)} failed", file=sys.stderr)
    return 1 if failed else 0
