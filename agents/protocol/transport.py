"""Zenoh settings and the callback -> asyncio bridge, shared by every process.

Facts measured on this machine (eclipse-zenoh 1.10.2):
- agents and observers are *clients* of a router (peer mode meshes every process);
- multicast scouting off, endpoints explicit (the defaults listen on all interfaces);
- ``transport.link.tx.lease`` 2000 ms: a hung process is declared dead in ~2 s (a killed
  one in milliseconds, when its socket closes); a host of several robots asks for
  ``agents.host.HOST_LEASE_MS`` (the router waits as long as the client's lease says);
- callbacks copy the payload and hand it to the event loop with
  ``call_soon_threadsafe``; no Zenoh call is ever made inside a callback;
- tick traffic uses congestion control BLOCK; publishers are declared once;
- a router whose peer vanishes without a FIN (a cable pulled, a radio out of range)
  closes that link at its lease on a receive-runtime worker, which then blocks for the
  TCP linger (10 s, fixed in zenoh-link-tcp): with fewer workers than links cut at once,
  the router reads nothing from anyone meanwhile and later leases are missed.
  ``size_router_runtime`` gives an embedded router one worker per session
  (docs/distributed.md, "Failure detection").
"""

from __future__ import annotations

import argparse
import asyncio
import collections
import json
import os
import re
import socket
import threading
from collections.abc import Callable
from pathlib import Path

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
LEASE_MS = 2000
# The Zenoh password when ``--user`` is given without ``--password`` (or with an empty
# one): a process's environment is readable only by its owner and root, its command
# line by every local user (ps). systemd units set it with EnvironmentFile= (deploy/).
PASSWORD_ENV = "DAEDALUS_ZENOH_PASSWORD"


ROUTER_RX_WORKERS_MAX = 256
# ZENOH_RUNTIME as it was before size_router_runtime changed it in this process: the
# agents a launcher starts from a world's process must not inherit the router's runtime
# (measured: ~70 rx threads in every agent process of `daedalus run`, docs/distributed.md).
_RUNTIME_BEFORE: list[str | None] = []


def agent_env() -> dict[str, str]:
    """The environment of an agent process started from this one: :data:`AGENT_ENV`
    under this process's environment, but without a router runtime this process set."""
    env = {**AGENT_ENV, **os.environ}
    if _RUNTIME_BEFORE:
        before = _RUNTIME_BEFORE[0]
        env["ZENOH_RUNTIME"] = AGENT_ENV["ZENOH_RUNTIME"] if before is None else before
    return env


def size_router_runtime(sessions: int) -> str:
    """Give this process's Zenoh receive runtime at least ``sessions + 2`` workers (4..256).

    Keeps every other runtime of ``ZENOH_RUNTIME`` (agents' one-worker :data:`AGENT_ENV`
    is often inherited) and a larger rx the user set. Must run before the process opens
    its first session: the runtime reads the variable once. Returns the value set."""
    workers = min(max(int(sessions) + 2, 4), ROUTER_RX_WORKERS_MAX)
    text = os.environ.get("ZENOH_RUNTIME", "").strip()
    rx = _RX_ENTRY.search(text)
    if rx is None or int(rx.group(1)) < workers:
        if not _RUNTIME_BEFORE:
            _RUNTIME_BEFORE.append(os.environ.get("ZENOH_RUNTIME"))
        others = _RX_ENTRY.sub("", text).strip().removeprefix("(").removesuffix(")")
        others = ", ".join(part.strip() for part in _split_entries(others))
        text = f"(rx: (worker_threads: {workers}){', ' + others if others else ''})"
        os.environ["ZENOH_RUNTIME"] = text
    return text


_RX_ENTRY = re.compile(r"rx:\s*\(\s*worker_threads:\s*(\d+)\s*\)\s*,?")


def _split_entries(text: str) -> list[str]:
    """Top-level comma-separated entries of a RON map body (``a: (..), b: (..)``)."""
    parts, depth, cur = [], 0, ""
    for ch in text:
        depth += (ch == "(") - (ch == ")")
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    parts.append(cur)
    return [p for p in parts if p.strip()]


def zenoh_config(mode: str, *, listen=(), connect=(), lease_ms: int = LEASE_MS,
                 config_file: str | None = None, user: str | None = None,
                 password: str | None = None, tls_ca: str | None = None):
    """A ``zenoh.Config`` for ``mode`` (router, client, peer) with scouting off;
    ``tls_ca``: the CA certificate that signed the router's (``tls/`` endpoints)."""
    import zenoh

    if config_file:
        path = Path(config_file)
        if not path.is_file():
            raise ValueError(f"{config_file}: no such Zenoh config file")
        cfg = zenoh.Config.from_file(str(path))
    else:
        cfg = zenoh.Config()
    cfg.insert_json5("mode", json.dumps(mode))
    cfg.insert_json5("scouting/multicast/enabled", "false")
    cfg.insert_json5("scouting/gossip/enabled", "false")
    if listen:
        cfg.insert_json5("listen/endpoints", json.dumps(list(listen)))
    elif mode != "router":
        cfg.insert_json5("listen/endpoints", "[]")
    if connect:
        cfg.insert_json5("connect/endpoints", json.dumps(list(connect)))
    cfg.insert_json5("transport/link/tx/lease", str(int(lease_ms)))
    if user is not None:
        # A per-user variable first (DAEDALUS_ZENOH_PASSWORD_AGENT_7 for agent-7), so one
        # launcher can start agents with identities of their own.
        per_user = f"{PASSWORD_ENV}_{user.upper().replace('-', '_')}"
        password = password or os.environ.get(per_user) or os.environ.get(PASSWORD_ENV, "")
        cfg.insert_json5("transport/auth/usrpwd/user", json.dumps(user))
        cfg.insert_json5("transport/auth/usrpwd/password", json.dumps(password))
    if tls_ca is not None:
        if not Path(tls_ca).is_file():
            raise ValueError(f"{tls_ca}: no such CA certificate")
        cfg.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(str(tls_ca)))
    return cfg


def add_zenoh_arguments(p: argparse.ArgumentParser, *, router: bool = False) -> None:
    """The one shared set of Zenoh options (as zenoh-python's examples do)."""
    if router:
        p.add_argument("--listen", default=None,
                       help=f"endpoint for the embedded router (default {DEFAULT_ENDPOINT})")
    p.add_argument("--connect", default=None,
                   help="router endpoint to connect to, e.g. tcp/127.0.0.1:7447")
    p.add_argument("--zenoh-config", default=None, help="a Zenoh JSON5 config file (deploy/)")
    p.add_argument("--user", default=None, help="Zenoh user name (access control)")
    p.add_argument("--password", default=None,
                   help=f"Zenoh password (default: ${PASSWORD_ENV}; a command line is "
                        "visible to every local user)")


def check_endpoint(text: str) -> str:
    proto, _, rest = text.partition("/")
    if proto not in ("tcp", "tls", "udp", "quic", "unixsock-stream") or not rest:
        raise ValueError(f"endpoint {text!r}: expected e.g. tcp/127.0.0.1:7447")
    return text


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port that is free right now on ``host`` (for tests and ``daedalus run``)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def port_free(endpoint: str) -> bool:
    proto, _, rest = endpoint.partition("/")
    host, _, port = rest.rpartition(":")
    if proto != "tcp" or not port.isdigit():
        return True
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host.strip("[]"), int(port)))
        except OSError:
            return False
    return True


def bridge(loop: asyncio.AbstractEventLoop, handler: Callable[[str, bytes], None]):
    """A Zenoh sample callback that copies key and payload and runs ``handler`` on ``loop``."""

    def callback(sample) -> None:
        key = str(sample.key_expr)
        data = sample.payload.to_bytes()
        try:
            loop.call_soon_threadsafe(handler, key, data)
        except RuntimeError:  # the loop is closed: the process is shutting down
            pass

    return callback


class Coalescer:
    """Hand many Zenoh samples to the loop with one wake-up per burst.

    The callback appends ``(key, payload)`` to a deque and schedules one drain on the
    loop only if none is pending; the drain runs ``handler`` for everything queued. A
    world receiving 100 actions per tick wakes its loop a few times instead of 100.
    """

    def __init__(self, loop: asyncio.AbstractEventLoop, handler: Callable[[str, bytes], None]):
        self.loop = loop
        self.handler = handler
        self.items: collections.deque = collections.deque()
        self.lock = threading.Lock()
        self.scheduled = False

    def callback(self, sample) -> None:
        item = (str(sample.key_expr), sample.payload.to_bytes())
        with self.lock:
            self.items.append(item)
            if self.scheduled:
                return
            self.scheduled = True
        try:
            self.loop.call_soon_threadsafe(self._drain)
        except RuntimeError:
            pass

    def _drain(self) -> None:
        while True:
            with self.lock:
                if not self.items:
                    self.scheduled = False
                    return
                batch = list(self.items)
                self.items.clear()
            for key, data in batch:
                self.handler(key, data)


# Environment for agent processes: one thread each for BLAS and Zenoh's runtimes, since
# a hundred agents share two cores (measured: idle BLAS threads and extra Tokio workers
# cost more than they give).
AGENT_ENV = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "ZENOH_RUNTIME": "(app: (worker_threads: 1), acc: (worker_threads: 1), "
                     "tx: (worker_threads: 1), rx: (worker_threads: 1), net: (worker_threads: 1))",
}


def liveliness_bridge(loop: asyncio.AbstractEventLoop, handler: Callable[[str, bool], None]):
    """A liveliness callback: ``handler(key, alive)`` on the loop."""
    import zenoh

    def callback(sample) -> None:
        key = str(sample.key_expr)
        alive = sample.kind == zenoh.SampleKind.PUT
        try:
            loop.call_soon_threadsafe(handler, key, alive)
        except RuntimeError:
            pass

    return callback
