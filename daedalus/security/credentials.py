"""A run's credentials: fresh random passwords, the router's dictionary, ACL and TLS.

``daedalus run`` and ``daedalus world`` secure every run unless told ``--insecure``:
they make a password for each robot (user ``agent-K``), the world, an observer and an
operator, and write, under ``RUN_DIR/credentials/`` (mode 0700, every file 0600):

- ``credentials.json``: the run, its endpoint, every user's password, the CA clients
  trust (TLS only). ``daedalus agent|launch|observe|command --credentials DIR`` and
  ``--run-dir RUN`` read it; ``daedalus credentials export`` writes a subset of it for
  another host.
- ``passwords``: the same passwords as the router's usrpwd dictionary (``user:password``).
- ``router.json5``: the embedded router's config: usrpwd, the ACL of
  ``daedalus.security.acl`` for these robots, and the TLS listener's certificate.
- ``ca.pem``, ``server.pem``, ``server.key``: a run-local CA and the router's server
  certificate, when the world listens beyond loopback (``daedalus.security.tls``).

A password never appears on a command line (``ps`` shows argv to every local user):
the launcher hands each agent process its own password in its environment.
"""

from __future__ import annotations

import ipaddress
import json
import secrets
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from daedalus.security.acl import access_control
from daedalus.security.files import CredentialsError, private_dir, read_private, write_private
from daedalus.security.tls import make_run_pki
from world.options import OPEN_WARNING  # noqa: F401 (said by every open run)

DIR = "credentials"
FILE = "credentials.json"
PASSWORDS = "passwords"
ROUTER = "router.json5"
VERSION = 1

OPEN = "open"
USRPWD_ACL = "usrpwd+ACL"
USRPWD_ACL_TLS = "usrpwd+ACL+TLS"
ROLES = ("world", "observer", "operator")


def agent_user(k: int) -> str:
    return f"agent-{int(k)}"


def endpoint_host(endpoint: str) -> str:
    """``tcp/127.0.0.1:7447`` -> ``127.0.0.1`` (brackets of an IPv6 address dropped)."""
    rest = endpoint.partition("/")[2]
    return rest.rpartition(":")[0].strip("[]")


def is_loopback(endpoint: str) -> bool:
    host = endpoint_host(endpoint)
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def secured_endpoint(listen: str) -> str:
    """The endpoint a secured world listens on: ``listen`` itself on loopback or when it
    is already ``tls/``; a ``tcp/`` listener beyond loopback becomes ``tls/`` (usrpwd
    alone would send every password and perception in clear over the network)."""
    proto, _, rest = listen.partition("/")
    if proto == "tcp" and not is_loopback(listen):
        return f"tls/{rest}"
    return listen


@dataclass
class Credentials:
    """The credentials of run ``run`` (a whole bundle or an exported subset)."""

    dir: Path
    run: str
    users: dict[str, str]
    endpoint: str | None = None
    ca: Path | None = None  # the CA certificate a client trusts (TLS), None on loopback
    groups: dict[str, list[int]] = field(default_factory=dict)

    @property
    def security(self) -> str:
        return USRPWD_ACL_TLS if self.ca is not None else USRPWD_ACL

    @property
    def router_config(self) -> Path:
        return self.dir / ROUTER

    def password(self, user: str) -> str:
        try:
            return self.users[user]
        except KeyError:
            have = describe_users(self.users)
            raise CredentialsError(f"{self.dir}: no password for {user!r} (it holds {have})"
                                   ) from None

    def client_kwargs(self, user: str) -> dict:
        """``zenoh_config`` keyword arguments for a client logging in as ``user``."""
        kw = {"user": user, "password": self.password(user)}
        if self.ca is not None:
            kw["tls_ca"] = str(self.ca)
        return kw

    def agents(self) -> list[int]:
        return sorted(int(u.split("-", 1)[1]) for u in self.users
                      if u.startswith("agent-") and u.split("-", 1)[1].isdigit())


def describe_users(users) -> str:
    """``agent-0..agent-59, observer`` for a message."""
    ids = sorted(int(u[6:]) for u in users if u.startswith("agent-") and u[6:].isdigit())
    others = sorted(u for u in users if not (u.startswith("agent-") and u[6:].isdigit()))
    parts = [f"agent-{ids[0]}..agent-{ids[-1]}" if len(ids) > 1 else f"agent-{ids[0]}"] if ids \
        else []
    return ", ".join(parts + others) or "no users"


def create(run_dir: Path, run: str, agents, *, listen: str,
           groups: dict[str, list[int]] | None = None,
           own_tls: tuple[str, str, str] | None = None) -> Credentials:
    """Fresh credentials for run ``run`` with robots ``agents`` listening on ``listen``
    (see the module docstring); ``groups``: host users (name -> robot ids) for processes
    of several robots; ``own_tls``: (certificate, key, CA) files of the operator's own
    instead of a run-local CA. Replaces any credentials the directory held."""
    d = private_dir(Path(run_dir) / DIR)
    agents = sorted(set(int(k) for k in agents))
    groups = {name: sorted(set(ids)) for name, ids in (groups or {}).items()}
    names = [*ROLES, *(agent_user(k) for k in agents), *groups]
    users = {u: secrets.token_urlsafe(24) for u in names}
    write_private(d / PASSWORDS, "".join(f"{u}:{p}\n" for u, p in users.items()))
    dictionary = str((d / PASSWORDS).resolve())
    router = {"mode": "router", "transport": {"auth": {"usrpwd": {"dictionary_file": dictionary}}},
              "access_control": access_control(run, agents, groups=groups)}
    ca = None
    if listen.startswith("tls/"):
        if own_tls is not None:
            cert, key, ca_text = (str(Path(p).resolve()) for p in own_tls)
            shutil.copyfile(ca_text, d / "ca.pem")
        else:
            host = endpoint_host(listen)
            if host in ("0.0.0.0", "::", ""):
                raise CredentialsError(
                    f"{listen}: listen on the address clients dial (the run's certificate "
                    "names it), or give certificates of your own (--tls-cert/--tls-key/--tls-ca)")
            ca_path, cert_path, key_path = make_run_pki(d, run, [host])
            cert, key = str(cert_path.resolve()), str(key_path.resolve())
        ca = d / "ca.pem"
        router["transport"]["link"] = {"tls": {"listen_certificate": cert,
                                               "listen_private_key": key}}
    write_private(d / ROUTER, json.dumps(router, indent=1) + "\n")
    creds = Credentials(d, run, users, listen, ca, groups)
    _write(creds)
    return creds


def _write(creds: Credentials) -> None:
    doc = {"v": VERSION, "run": creds.run, "endpoint": creds.endpoint, "users": creds.users,
           "ca": None if creds.ca is None else creds.ca.name, "groups": creds.groups,
           "security": creds.security}
    write_private(creds.dir / FILE, json.dumps(doc, indent=1) + "\n")


def load(path: Path) -> Credentials:
    """The credentials in ``path`` (a credentials directory, or a run directory holding
    one); CredentialsError with one line when missing, unreadable or too open."""
    path = Path(path)
    d = path / DIR if (path / DIR).is_dir() and not (path / FILE).exists() else path
    raw = read_private(d / FILE)
    try:
        doc = json.loads(raw)
        if doc.get("v") != VERSION:
            raise ValueError(f"version {doc.get('v')}, expected {VERSION}")
        users = doc["users"]
        if not isinstance(users, dict) or not all(isinstance(u, str) and isinstance(p, str)
                                                  for u, p in users.items()):
            raise ValueError("bad users")
        run = str(doc["run"])
        ca = None if doc.get("ca") is None else d / str(doc["ca"])
        groups = {str(k): [int(x) for x in v] for k, v in (doc.get("groups") or {}).items()}
    except (ValueError, KeyError, TypeError) as exc:
        raise CredentialsError(f"{d / FILE}: not a daedalus credentials file ({exc})") from None
    if ca is not None and not ca.is_file():
        raise CredentialsError(f"{d}: its CA certificate {ca.name} is missing")
    return Credentials(d, run, users, doc.get("endpoint"), ca, groups)


def find(run_dir: Path) -> Credentials | None:
    """The credentials of the run in ``run_dir``, or None if it ran open (no directory)."""
    if not (Path(run_dir) / DIR).exists():
        return None
    return load(Path(run_dir) / DIR)


def export(creds: Credentials, out: Path, *, agents=(), roles=(), groups=(),
           endpoint: str | None = None) -> Credentials:
    """Write the credentials one host needs into ``out`` (0700): the passwords of robots
    ``agents``, of ``roles`` (observer, operator, world) and host ``groups``, the CA
    certificate, the endpoint; no router config and no other user's password."""
    out = Path(out)
    if out.exists() and out.resolve() == creds.dir.resolve():
        raise CredentialsError(f"{out}: that is the run's own credentials directory")
    users = {}
    for u in [*(agent_user(k) for k in agents), *roles, *groups]:
        users[u] = creds.password(u)
    out = private_dir(out)
    ca = None
    if creds.ca is not None:
        ca = out / "ca.pem"
        write_private(ca, creds.ca.read_bytes())
    sub = Credentials(out, creds.run, users, endpoint or creds.endpoint, ca,
                      {g: creds.groups[g] for g in groups if g in creds.groups})
    _write(sub)
    return sub
