#!/usr/bin/env python3
"""A standalone Zenoh router from a config file, for hosts without ``zenohd``.

    python3 deploy/zenoh_router.py /etc/daedalus/router.json5 [--user host-b]

The config is used as written (mode must be "router"; listen, connect, TLS, usrpwd and
access_control all come from the file), except that ``--user`` (or the file's
``transport.auth.usrpwd.user``) gets its password from ``$DAEDALUS_ZENOH_PASSWORD`` when
that is set, so a host router's own password need not sit in the file. It runs until
SIGTERM or SIGINT, then closes the session (clients see the router leave at once).
Exit status: 0 on a signal, 2 when the config is refused or the router cannot start.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading

PASSWORD_ENV = "DAEDALUS_ZENOH_PASSWORD"  # the same as agents/protocol/transport.py


def load(path: str, user: str | None = None):
    import zenoh

    cfg = zenoh.Config.from_file(path)
    mode = json.loads(cfg.get_json("mode") or "null")
    if mode != "router":
        raise ValueError(f"{path}: mode is {mode!r}, expected \"router\"")
    if user is not None:
        cfg.insert_json5("transport/auth/usrpwd/user", json.dumps(user))
    password = os.environ.get(PASSWORD_ENV)
    if password and json.loads(cfg.get_json("transport/auth/usrpwd/user") or "null"):
        cfg.insert_json5("transport/auth/usrpwd/password", json.dumps(password))
    return cfg


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="a standalone Zenoh router from a config file")
    p.add_argument("config", help="router JSON5 config (deploy/zenoh/router.json5)")
    p.add_argument("--user", default=None,
                   help=f"user name for the links this router opens (password: ${PASSWORD_ENV})")
    a = p.parse_args(argv)
    import zenoh

    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    try:
        session = zenoh.open(load(a.config, a.user))
    except Exception as exc:  # ZError, ValueError: a refused config or a busy port
        print(f"zenoh_router: {exc}", file=sys.stderr)
        return 2
    print(f"zenoh_router: router {session.info.zid()} up ({a.config})", file=sys.stderr,
          flush=True)
    try:
        while not stop.wait(1.0):
            pass
    finally:
        session.close()
    print("zenoh_router: stopped", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
