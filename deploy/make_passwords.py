#!/usr/bin/env python3
"""Random Zenoh passwords: the router's dictionary file and one env file per user.

    .venv/bin/python deploy/make_passwords.py --agents 60 --user world --user observer \\
        --user operator --out /etc/daedalus/passwords --env-dir /etc/daedalus/secrets

writes ``/etc/daedalus/passwords`` (``user:password`` a line, the format of Zenoh's
``transport.auth.usrpwd.dictionary_file``) and ``/etc/daedalus/secrets/<user>.env``
(``DAEDALUS_ZENOH_PASSWORD=...``, for systemd's ``EnvironmentFile=``), every file mode
0600 and never overwritten (``--force`` to replace). Passwords are 32 random URL-safe
characters from :mod:`secrets`. These files never go in the repository.

The dictionary format has no comments: a line without ``:`` makes Zenoh refuse the whole
file, and a ``# note: ...`` line would define a user named ``# note``.
"""

from __future__ import annotations

import argparse
import os
import secrets
import sys
from pathlib import Path


def write_private(path: Path, text: str, force: bool) -> None:
    flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if force else os.O_EXCL)
    fd = os.open(path, flags, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.chmod(path, 0o600)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="random Zenoh passwords for a daedalus deployment")
    p.add_argument("--agents", default="0", help="N: users agent-0 .. agent-(N-1); or 30-59")
    p.add_argument("--user", action="append", default=[], help="another user (world, host-b...)")
    p.add_argument("--out", required=True, help="the dictionary file to write")
    p.add_argument("--env-dir", default=None, help="also write <user>.env files here")
    p.add_argument("--force", action="store_true", help="replace existing files")
    a = p.parse_args(argv)
    from daedalus.security.acl import parse_ids

    try:
        users = [*a.user, *(f"agent-{k}" for k in parse_ids(a.agents))]
    except ValueError as exc:
        print(f"make_passwords: {exc}", file=sys.stderr)
        return 2
    bad = [u for u in users if not u or ":" in u or "\n" in u or u.startswith("#")]
    if bad or len(set(users)) != len(users) or not users:
        print(f"make_passwords: bad or repeated user names {bad or users}", file=sys.stderr)
        return 2
    pw = {u: secrets.token_urlsafe(24) for u in users}
    try:
        write_private(Path(a.out), "".join(f"{u}:{pw[u]}\n" for u in users), a.force)
        if a.env_dir:
            d = Path(a.env_dir)
            d.mkdir(mode=0o700, parents=True, exist_ok=True)
            for u in users:
                write_private(d / f"{u}.env", f"DAEDALUS_ZENOH_PASSWORD={pw[u]}\n", a.force)
    except FileExistsError as exc:
        print(f"make_passwords: {exc.filename} exists (--force replaces it)", file=sys.stderr)
        return 1
    print(f"wrote {len(users)} users to {a.out}" + (f" and {a.env_dir}/*.env" if a.env_dir else ""),
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
