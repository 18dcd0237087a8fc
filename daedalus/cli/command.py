"""``daedalus command pause|resume|stop|abort``: the operator's override (thesis §9.3).

The command goes to the world and to every agent (``command/<verb>``). ``abort`` stops
every body at once (motors off on hardware: the agent's body stops before anything
else) and is logged in the record. The command waits for the world's status to show
the effect (paused, running, ended, aborted) and says so; it never waits forever.
"""

from __future__ import annotations

import getpass
import threading

from agents.protocol.transport import add_zenoh_arguments
from daedalus.cli.common import open_client_session, print_json
from daedalus.cli.errors import UserError
from daedalus.cli.security_opts import add_client_security

EXPECT = {"pause": ("paused",), "resume": ("running",), "stop": ("ended", "aborted"),
          "abort": ("aborted", "ended")}


def add_parser(sub) -> None:
    p = sub.add_parser("command", help="operator command to a running world and its agents")
    p.add_argument("verb", choices=list(EXPECT), help="what to do")
    add_zenoh_arguments(p)
    add_client_security(p, run_dir=True)
    p.add_argument("--run", default=None, help="run name (default: the only live run)")
    p.add_argument("--reason", default="", help="why (logged in the record)")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the effect")
    p.add_argument("--json", action="store_true", help="print the outcome as JSON")
    p.set_defaults(func=main)


def main(args) -> int:
    import zenoh

    from agents.protocol import keys
    from agents.protocol.messages import CommandMsg, ProtocolError, StatusMsg
    from observer.live import discover_runs

    session = open_client_session(args, "operator")
    with session:
        run = args.run
        if run is None:
            runs = discover_runs(session)
            if len(runs) != 1:
                raise UserError("no running world found" if not runs else
                                f"several runs are live ({', '.join(runs)}): pick one with --run")
            run = runs[0]
        try:
            keys.check_run(run)
        except ValueError as exc:
            raise UserError(str(exc)) from None
        seen = threading.Event()
        state = {"value": None}

        def on_status(sample) -> None:
            try:
                s = StatusMsg.decode(sample.payload.to_bytes())
            except ProtocolError:
                return
            state["value"] = s.state
            if s.state in EXPECT[args.verb]:
                seen.set()

        sub = session.declare_subscriber(keys.status(run), on_status)
        operator = args.user or getpass.getuser()
        session.put(keys.command(run, args.verb),
                    CommandMsg(run, args.verb, operator=operator, reason=args.reason).encode(),
                    congestion_control=zenoh.CongestionControl.BLOCK)
        ok = seen.wait(args.timeout)
        sub.undeclare()
    outcome = {"run": run, "verb": args.verb, "operator": operator, "confirmed": ok,
               "state": state["value"]}
    if args.json:
        print_json(outcome)
    elif ok:
        print(f"{args.verb}: run {run} is {state['value']}")
    else:
        print(f"{args.verb}: sent to run {run}, but the world did not confirm within "
              f"{args.timeout:g} s (last state: {state['value'] or 'none seen'})")
    return 0 if ok else 1
