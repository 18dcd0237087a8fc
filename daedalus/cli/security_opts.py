"""How a command secures its run (world side) or finds the credentials to join or watch
one (client side). The rules of ``daedalus.security``; docs/security.md says why."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from daedalus.cli.errors import UserError


def zenoh_kwargs(args) -> dict:
    """``zenoh_config`` keyword arguments from the shared Zenoh options."""
    kw = {}
    if getattr(args, "zenoh_config", None):
        kw["config_file"] = args.zenoh_config
    if getattr(args, "user", None):
        kw["user"] = args.user
        kw["password"] = args.password
    if getattr(args, "tls_ca", None) and not hasattr(args, "tls_cert"):  # a client's CA
        kw["tls_ca"] = args.tls_ca
    return kw


def add_world_security(p: argparse.ArgumentParser) -> None:
    """``daedalus run`` / ``daedalus world``: secured unless ``--insecure``."""
    p.add_argument("--insecure", action="store_true",
                   help="run open, with no credentials: any local process can join and "
                        "command the run (default: fresh credentials under the run directory)")
    p.add_argument("--tls-cert", default=None,
                   help="a certificate of your own for a TLS listener (default: one made for "
                        "the run, signed by a CA of the run's own)")
    p.add_argument("--tls-key", default=None, help="the private key of --tls-cert")
    p.add_argument("--tls-ca", default=None,
                   help="the CA certificate clients trust for --tls-cert (exported with the "
                        "credentials)")


def add_client_security(p: argparse.ArgumentParser, run_dir: bool = False) -> None:
    """Clients: ``--credentials DIR`` (and ``--run-dir RUN`` for observe and command)."""
    p.add_argument("--credentials", default=None, metavar="DIR",
                   help="the run's credentials (RUN_DIR/credentials, or a directory of "
                        "daedalus credentials export); the password never goes on a command line")
    if run_dir:
        p.add_argument("--run-dir", default=None,
                       help="attach to the run in this directory: its endpoint, name and "
                            "credentials (default: your only live run on this machine)")
    p.add_argument("--tls-ca", default=None, help="CA certificate of a tls/ router")


def secure_world(args, run: str, run_dir: Path, agents, listen: str | None):
    """``(listen, zenoh_kwargs, credentials, security)`` of a world about to start.

    ``--insecure``: open, said loudly. A Zenoh config or a standalone router of the
    operator's own (``--zenoh-config``, ``--connect``): used as given ("as configured").
    Else fresh credentials in ``run_dir/credentials`` and the embedded router's config
    from them; a listener beyond loopback becomes TLS."""
    from daedalus.security import credentials as cr
    from world.options import OPEN_WARNING

    kwargs = zenoh_kwargs(args)
    if getattr(args, "insecure", False):
        print(f"WARNING: {OPEN_WARNING} (--insecure)", file=sys.stderr, flush=True)
        return listen, kwargs, None, "open"
    if listen is None or kwargs.get("config_file"):
        return listen, kwargs, None, "as configured"
    own = (args.tls_cert, args.tls_key, args.tls_ca)
    if any(own) and not all(own):
        raise UserError("--tls-cert, --tls-key and --tls-ca go together")
    for f in filter(None, own):
        if not Path(f).is_file():
            raise UserError(f"{f}: no such file")
    groups = host_groups(getattr(args, "host_group", None) or [])
    k = getattr(args, "per_process", None)
    if k:
        from agents.host import host_name
        from daedalus.launcher import chunks

        groups.update({host_name(g): g for g in chunks(sorted(agents), k)})
    secured = cr.secured_endpoint(listen)
    if secured != listen:
        print(f"listening on {secured}: beyond loopback the run speaks TLS", file=sys.stderr,
              flush=True)
    try:
        creds = cr.create(run_dir, run, agents, listen=secured, groups=groups,
                          own_tls=own if all(own) else None)
    except (cr.CredentialsError, OSError) as exc:
        raise UserError(str(exc)) from None
    return secured, {"config_file": str(creds.router_config)}, creds, creds.security


def host_groups(texts) -> dict[str, list[int]]:
    """``["0-8", "b=9-17"]`` -> ``{"h0-8": [0..8], "b": [9..17]}``."""
    from agents.host import host_name
    from agents.protocol import keys
    from daedalus.launcher import parse_ids

    out = {}
    for text in texts:
        name, sep, ids = text.rpartition("=")
        try:
            robots = parse_ids(ids)
            name = keys.check_host(name) if sep else host_name(robots)
        except ValueError as exc:
            raise UserError(f"--host-group {text!r}: {exc}") from None
        if name in out:
            raise UserError(f"--host-group: {name!r} given twice")
        out[name] = robots
    return out


def resumed_security(run_dir: Path, listen: str | None):
    """``(listen, zenoh_kwargs, credentials, security)`` of a world resumed in
    ``run_dir``: its own credentials again (its agents still hold them), or open if it
    ran open."""
    from daedalus.security import credentials as cr

    try:
        creds = cr.find(run_dir)
    except cr.CredentialsError as exc:
        raise UserError(str(exc)) from None
    if creds is None:
        return listen, {}, None, "open"
    return (cr.secured_endpoint(listen) if listen else listen,
            {"config_file": str(creds.router_config)}, creds, creds.security)


def load_credentials(path) -> object:
    from daedalus.security import credentials as cr

    try:
        return cr.load(Path(path))
    except cr.CredentialsError as exc:
        raise UserError(str(exc)) from None


def client_login(args, role: str):
    """``(connect, run, zenoh_kwargs)`` for ``daedalus observe`` / ``command`` logging in
    as ``role`` (observer, operator). The credentials come from ``--credentials``, from
    ``--run-dir``, or from this user's only live run (``daedalus.run_registry``); a run
    that is open needs none. Explicit ``--user``/``--zenoh-config`` are used as given."""
    from daedalus import run_registry
    from daedalus.security import credentials as cr

    kwargs = zenoh_kwargs(args)
    connect, run = args.connect, args.run
    if args.tls_ca:
        kwargs["tls_ca"] = args.tls_ca
    if args.user or kwargs.get("config_file"):
        return connect, run, kwargs
    creds = None
    if args.credentials:
        creds = load_credentials(args.credentials)
    elif getattr(args, "run_dir", None):
        d = Path(args.run_dir)
        if not d.is_dir():
            raise UserError(f"{d}: no such run directory")
        try:
            creds = cr.find(d)
        except cr.CredentialsError as exc:
            raise UserError(str(exc)) from None
        if connect is None:
            connect = _config_endpoint(d)
        run = run or _config_run(d)
    else:
        mine = [r for r in run_registry.live()
                if (run is None or r.run == run) and (connect is None or r.endpoint == connect)]
        if len(mine) > 1:
            names = ", ".join(f"{r.run} ({r.run_dir})" for r in mine[:4])
            raise UserError(f"{len(mine)} of your runs are live ({names}): pick one with "
                            "--run-dir")
        if mine:
            live = mine[0]
            connect, run = connect or live.endpoint, run or live.run
            try:
                creds = cr.find(live.run_dir)
            except cr.CredentialsError as exc:
                raise UserError(str(exc)) from None
        elif connect is None:  # nothing named, nothing live: say that, not a login error
            which = f" named {run!r}" if run else ""
            raise UserError(f"no live run{which} on this machine: start one (daedalus run, or "
                            "daedalus world), or reach another machine's with --credentials "
                            "DIR --connect tcp/HOST:PORT")
    if creds is not None:
        try:
            kwargs.update(creds.client_kwargs(role))
        except cr.CredentialsError as exc:
            raise UserError(str(exc)) from None
        connect, run = connect or creds.endpoint, run or creds.run
    return connect, run, kwargs


def _config(d: Path) -> dict:
    try:
        return json.loads((d / "config.json").read_text())
    except (OSError, ValueError):
        return {}


def _config_endpoint(d: Path) -> str | None:
    return _config(d).get("listen")


def _config_run(d: Path) -> str | None:
    return _config(d).get("run")
