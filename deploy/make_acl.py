#!/usr/bin/env python3
"""Write the Zenoh router's ``access_control`` for one daedalus run, by hand (the
multi-host deployment of docs/deploy.md). The rules are ``daedalus.security.acl``'s,
the code that secures every ``daedalus run``: run this with the project's Python.

Usage::

    .venv/bin/python deploy/make_acl.py --run demo --agents 4 > acl.json5     # the block alone
    .venv/bin/python deploy/make_acl.py --run demo --agents 0-29 --router host-b=30-59 \\
        --router-by both --template deploy/zenoh/router.json5 --out /etc/daedalus/router.json5
    .venv/bin/python deploy/make_acl.py --run demo --agents 30-59 --upstream world-router \\
        --template deploy/zenoh/host-router.json5 --out /etc/daedalus/router.json5

``--agents N`` means ids 0..N-1; ``--agents 30-59`` or ``0-9,12`` lists ids. With
``--template`` the text between the ``BEGIN access_control`` and ``END access_control``
marker comments is replaced (Zenoh configs cannot include other files) and, if
eclipse-zenoh is importable, the result is loaded with ``zenoh.Config.from_file``
(unknown keys or message kinds are errors there).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from daedalus.security.acl import (  # noqa: F401 (what this script offers its importers)
    BEGIN,
    END,
    access_control,
    block,
    check_config,
    fill_template,
    parse_ids,
)


def _group(text: str) -> tuple[str, list[int]]:
    name, sep, ids = text.partition("=")
    if not sep or not re.match(r"^[A-Za-z0-9_.-]{1,64}$", name):
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=30-59")
    try:
        return name, parse_ids(ids) if "-" in ids or "," in ids else [int(ids)]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--run", required=True, help="run name (daedalus world --run)")
    p.add_argument("--agents", default="0",
                   help="per-agent users agent-K: N (ids 0..N-1) or ids like 0-29,40")
    p.add_argument("--group", action="append", type=_group, default=[],
                   help="NAME=30-59: one user name for these agents (daedalus launch --user)")
    p.add_argument("--router", action="append", type=_group, default=[],
                   help="NAME=30-59: a host router linked to this one, serving these agents")
    p.add_argument("--upstream", default=None,
                   help="host-router mode: certificate CN of the world's router; no world, "
                        "observer or operator subjects are written")
    p.add_argument("--world", default="world", help="the world's user name")
    p.add_argument("--observer", action="append", default=None, help="observer user name(s)")
    p.add_argument("--operator", action="append", default=None, help="operator user name(s)")
    p.add_argument("--by", choices=["username", "cert", "both"], default="username",
                   help="match subjects on usrpwd user names, TLS cert common names, or both")
    p.add_argument("--router-by", choices=["username", "cert", "both"], default=None,
                   help="the same for --router subjects (default: --by; 'both' recommended)")
    p.add_argument("--template", default=None, help="a config file with the marker block")
    p.add_argument("--out", default=None, help="write here (default: stdout)")
    a = p.parse_args(argv)
    host = a.upstream is not None
    try:
        acl = access_control(
            a.run, parse_ids(a.agents), groups=dict(a.group), routers=dict(a.router),
            world=None if host else a.world, upstream=a.upstream, by=a.by,
            router_by=a.router_by,
            observers=() if host else a.observer or ["observer"],
            operators=() if host else a.operator or ["operator"])
        if a.template:
            text = fill_template(Path(a.template).read_text(), acl)
        else:
            text = "{\n" + block(acl) + "\n}\n"
    except (OSError, ValueError) as exc:
        print(f"make_acl: {exc}", file=sys.stderr)
        return 2
    if a.out:
        out = Path(a.out)
        out.write_text(text)
        try:
            check_config(out)
        except ImportError:
            print("eclipse-zenoh not importable: the output was not checked", file=sys.stderr)
        except Exception as exc:  # zenoh's ZError
            print(f"make_acl: Zenoh refuses {out}: {exc}", file=sys.stderr)
            return 1
        print(f"wrote {out}: {len(acl['rules'])} rules, {len(acl['subjects'])} subjects",
              file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
