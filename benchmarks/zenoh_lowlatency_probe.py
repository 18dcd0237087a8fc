"""Does Zenoh's low-latency unicast transport deliver every message? A probe.

``transport/unicast/lowlatency`` writes each message to the socket from the thread that
puts it, with no send queue and no send thread: one thread wake-up fewer per message
on each side, which is what a lockstep of a process per robot pays most for. This
probe checks the other half of the bargain, delivery, before anyone makes it a
default::

    python benchmarks/zenoh_lowlatency_probe.py [--rounds 3] [--json]

A router and a client on loopback, both with the transport under test (``universal``:
Zenoh's default; ``lowlatency``: with QoS off, as it requires), subscribe to each
other; half a second after the sessions open, each puts ``--rounds`` bursts of messages
of several sizes back to back (BLOCK congestion control, the tick traffic's).
Prints, per transport and direction, how many of the messages put arrived. Nothing is
retried: a message lost is one the transport dropped without an error.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

SIZES = (100, 60_000, 70_000, 200_000, 1_000_000)  # bytes; the tick's are at the small end
SETTLE_S = 0.5  # s between the sessions opening and the first burst
DRAIN_S = 5.0  # s at most to wait for the bursts' messages, both ways together


def _config(mode: str, lowlatency: bool, endpoint: str):
    """The echo floor's loopback config (scouting off, explicit endpoints), with the
    transport under test."""
    from daedalus.bench.echo_floor import _config as echo_config

    cfg = (echo_config("router", listen=endpoint) if mode == "router"
           else echo_config("client", connect=endpoint))
    if lowlatency:
        cfg.insert_json5("transport/unicast/lowlatency", "true")
        cfg.insert_json5("transport/unicast/qos/enabled", "false")
    return cfg


class _Counter:
    """Messages received, by size; ``wait(n)`` until ``n`` arrived (bounded)."""

    def __init__(self) -> None:
        self.lock = threading.Condition()
        self.sizes: list[int] = []

    def __call__(self, sample) -> None:
        with self.lock:
            self.sizes.append(len(sample.payload.to_bytes()))
            self.lock.notify_all()

    def wait(self, n: int, timeout: float) -> None:
        with self.lock:
            self.lock.wait_for(lambda: len(self.sizes) >= n, timeout)


def probe(lowlatency: bool, rounds: int) -> dict:
    """One router and one client with the transport under test: per direction, the
    messages put and those that arrived, by size."""
    import zenoh

    from agents.protocol.transport import free_port

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    block = zenoh.CongestionControl.BLOCK
    with zenoh.open(_config("router", lowlatency, endpoint)) as router, \
            zenoh.open(_config("client", lowlatency, endpoint)) as client:
        at_client, at_router = _Counter(), _Counter()
        subs = [client.declare_subscriber("probe/down", at_client),
                router.declare_subscriber("probe/up", at_router)]
        down = router.declare_publisher("probe/down", congestion_control=block)
        up = client.declare_publisher("probe/up", congestion_control=block)
        time.sleep(SETTLE_S)
        put = 0
        for _ in range(rounds):
            for size in SIZES:
                payload = b"x" * size
                down.put(payload)
                up.put(payload)
                put += 1
        deadline = time.monotonic() + DRAIN_S
        at_client.wait(put, DRAIN_S)
        at_router.wait(put, max(0.0, deadline - time.monotonic()))
        for s in subs:
            s.undeclare()
    out = {}
    for name, got in (("router to client", at_client), ("client to router", at_router)):
        out[name] = {str(size): {"put": rounds, "arrived": got.sizes.count(size)}
                     for size in SIZES}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="zenoh_lowlatency_probe.py",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3, help="bursts of every size (default 3)")
    ap.add_argument("--json", action="store_true", help="print the counts as JSON")
    a = ap.parse_args(argv)
    if a.rounds < 1:
        ap.error("--rounds must be at least 1")
    result = {name: probe(ll, a.rounds) for name, ll in (("universal", False),
                                                        ("lowlatency", True))}
    if a.json:
        print(json.dumps(result, indent=1))
        return 0
    for transport, directions in result.items():
        for direction, by_size in directions.items():
            cells = "  ".join(f"{size} B {c['arrived']}/{c['put']}"
                              for size, c in by_size.items())
            print(f"{transport:10s} {direction:16s} {cells}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
