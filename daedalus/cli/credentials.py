"""``daedalus credentials``: what a secured run's credentials hold, and the files one
other host needs to join it (``export``)."""

from __future__ import annotations

from daedalus.cli.errors import UserError
from daedalus.cli.security_opts import load_credentials


def add_parser(sub) -> None:
    p = sub.add_parser("credentials", help="a secured run's credentials: show them (no "
                                           "secrets) or export what one host needs")
    verbs = p.add_subparsers(dest="verb", metavar="VERB")
    verbs.required = True
    show = verbs.add_parser("show", help="the run, endpoint, security and users (no passwords)")
    show.add_argument("source", metavar="RUN_DIR|DIR", help="a run directory or credentials dir")
    show.set_defaults(func=main)
    ex = verbs.add_parser("export", help="write the credentials one host needs into --out")
    ex.add_argument("source", metavar="RUN_DIR|DIR", help="a run directory or credentials dir")
    ex.add_argument("--agents", default=None,
                    help="robot ids whose passwords the host gets, e.g. 30-59")
    ex.add_argument("--host", action="append", default=[], metavar="NAME",
                    help="a host group user of the run (processes of several robots)")
    ex.add_argument("--observer", action="store_true", help="include the observer's login")
    ex.add_argument("--operator", action="store_true", help="include the operator's login")
    ex.add_argument("--endpoint", default=None,
                    help="the endpoint that host dials (default: the world's listener)")
    ex.add_argument("--out", required=True, help="a new directory (mode 0700) for the files")
    ex.set_defaults(func=main)


def main(args) -> int:
    from daedalus.launcher import parse_ids
    from daedalus.security import credentials as cr

    creds = load_credentials(args.source)
    if args.verb == "show":
        print(f"run {creds.run} on {creds.endpoint}: {creds.security}; "
              f"users {cr.describe_users(creds.users)}"
              + (f"; CA {creds.ca}" if creds.ca else ""))
        return 0
    try:
        ids = parse_ids(args.agents) if args.agents else []
    except ValueError as exc:
        raise UserError(str(exc)) from None
    roles = [r for r, on in (("observer", args.observer), ("operator", args.operator)) if on]
    if not (ids or roles or args.host):
        raise UserError("nothing to export: give --agents, --host, --observer or --operator")
    try:
        out = cr.export(creds, args.out, agents=ids, roles=roles, groups=args.host,
                        endpoint=args.endpoint)
    except (cr.CredentialsError, OSError) as exc:
        raise UserError(str(exc)) from None
    print(f"wrote {out.dir}: {cr.describe_users(out.users)} of run {out.run} "
          f"({out.security}; endpoint {out.endpoint}). On that host: daedalus launch "
          f"--credentials {out.dir} --agents {args.agents or '...'}")
    return 0
