"""A host's session outlives a stall that drops a lone robot's: the router waits for a
client as long as the client's own lease says (real Zenoh sessions, a real process frozen
with SIGSTOP), and a host asks for HOST_LEASE_MS where a robot alone keeps LEASE_MS."""

from __future__ import annotations

import asyncio
import os
import signal
import subprocess
import sys
import threading

import pytest

from agents import lifecycle
from agents.host import HOST_LEASE_MS, Host
from agents.process import Agent
from agents.protocol.transport import AGENT_ENV, LEASE_MS, free_port, zenoh_config

STALL_S = 3.5  # longer than LEASE_MS, well within HOST_LEASE_MS

CLIENT = """
import sys, threading
import zenoh
from agents.protocol.transport import zenoh_config
s = zenoh.open(zenoh_config("client", connect=[sys.argv[1]], lease_ms=int(sys.argv[2])))
token = s.liveliness().declare_token(sys.argv[3])
print("up", flush=True)
threading.Event().wait(60)  # bounded life: the test kills it long before
"""


def _token_dropped_during_a_stall(router_ep: str, session, lease_ms: int, key: str) -> bool:
    """Start a client with ``lease_ms`` holding token ``key``, freeze it for STALL_S s;
    True if the router dropped its token while it was frozen."""
    seen, dropped = threading.Event(), threading.Event()

    def on_token(sample) -> None:
        if str(sample.key_expr) == key:
            (dropped if str(sample.kind).endswith("DELETE") else seen).set()

    sub = session.liveliness().declare_subscriber(key, on_token)
    env = {**os.environ, **AGENT_ENV}
    p = subprocess.Popen([sys.executable, "-c", CLIENT, router_ep, str(lease_ms), key],
                         stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert p.stdout.readline().strip() == "up"
        # frozen only once the router has its token: declared is not yet sent, and a
        # token the router never had is never dropped (seen under load)
        assert seen.wait(10), "the router never saw the client's token"
        os.kill(p.pid, signal.SIGSTOP)
        try:
            return dropped.wait(STALL_S)
        finally:
            os.kill(p.pid, signal.SIGCONT)
    finally:
        p.kill()
        p.communicate(timeout=10)
        sub.undeclare()


def test_a_stall_drops_a_lone_robots_session_and_not_a_hosts():
    import zenoh

    ep = f"tcp/127.0.0.1:{free_port('127.0.0.1')}"
    with zenoh.open(zenoh_config("router", listen=[ep], lease_ms=LEASE_MS)) as s:
        assert _token_dropped_during_a_stall(ep, s, LEASE_MS, "lease/alive/robot")
        assert not _token_dropped_during_a_stall(ep, s, HOST_LEASE_MS, "lease/alive/host")


@pytest.mark.parametrize("owner, want", [
    (lambda: Host(None, [0, 1], "tcp/127.0.0.1:1"), HOST_LEASE_MS),
    (lambda: Agent(None, 0, "tcp/127.0.0.1:1"), LEASE_MS),
])
def test_a_hosts_session_asks_for_the_longer_lease(monkeypatch, owner, want):
    """The configuration the owner's session is opened with (no config: the open fails,
    as an unreachable router's would, and the owner exits 2)."""
    asked = {}

    def config(mode, **kw):
        asked.update(kw)

    monkeypatch.setattr(lifecycle, "zenoh_config", config)
    o = owner()
    o.parent_pid = None
    assert asyncio.run(lifecycle.run_session(o, None, lambda: None)) == 2
    assert asked["lease_ms"] == want
