"""The thinnest possible lockstep over Zenoh: how fast can N agent processes answer at all?

One router process publishes a fixed payload to N per-agent keys and waits for N
replies; each agent is a Zenoh client whose subscriber callback either hands the
payload to asyncio, which puts the reply (``--mode asyncio``, the shape of
``daedalus agent``), or puts the reply from inside the callback (``--mode callback``,
which the design rules out). No decoding, no physics, no mind, no numpy: whatever
``daedalus bench distributed`` measures can only be slower than this.

    python benchmarks/zenoh_echo_floor.py --agents 100 --ticks 1000 --mode asyncio

Prints ticks/s. Scouting off, loopback only, every wait bounded; the agents are killed
on exit.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import subprocess
import sys
import threading
import time

import zenoh

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from agents.protocol.transport import AGENT_ENV, free_port  # noqa: E402


def _config(mode: str, listen: str | None = None, connect: str | None = None):
    cfg = zenoh.Config()
    cfg.insert_json5("mode", json.dumps(mode))
    cfg.insert_json5("scouting/multicast/enabled", "false")
    cfg.insert_json5("scouting/gossip/enabled", "false")
    cfg.insert_json5("listen/endpoints", json.dumps([listen] if listen else []))
    if connect:
        cfg.insert_json5("connect/endpoints", json.dumps([connect]))
    return cfg


def agent(k: int, endpoint: str, mode: str) -> None:
    with zenoh.open(_config("client", connect=endpoint)) as s:
        pub = s.declare_publisher(f"echo/a/{k}",
                                  congestion_control=zenoh.CongestionControl.BLOCK)
        if mode == "callback":
            s.declare_subscriber(f"echo/p/{k}", lambda smp: pub.put(smp.payload.to_bytes()))
            s.liveliness().declare_token(f"echo/alive/{k}")
            time.sleep(3600)
            return

        async def main() -> None:
            loop = asyncio.get_running_loop()

            def callback(smp) -> None:
                loop.call_soon_threadsafe(pub.put, smp.payload.to_bytes())

            s.declare_subscriber(f"echo/p/{k}", callback)
            s.liveliness().declare_token(f"echo/alive/{k}")
            await asyncio.sleep(3600)

        asyncio.run(main())


def router(n: int, ticks: int, mode: str) -> float:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    with zenoh.open(_config("router", listen=endpoint)) as s:
        pubs = [s.declare_publisher(f"echo/p/{k}",
                                    congestion_control=zenoh.CongestionControl.BLOCK)
                for k in range(n)]
        lock, done, got, alive = threading.Lock(), threading.Event(), [0], set()

        def on_reply(_smp) -> None:
            with lock:
                got[0] += 1
                if got[0] == n:
                    done.set()

        s.declare_subscriber("echo/a/*", on_reply)
        s.liveliness().declare_subscriber("echo/alive/*",
                                          lambda smp: alive.add(str(smp.key_expr)),
                                          history=True)
        env = {**os.environ, **AGENT_ENV}
        procs = [subprocess.Popen([sys.executable, __file__, "--agent", str(k),
                                   "--endpoint", endpoint, "--mode", mode], env=env)
                 for k in range(n)]
        try:
            deadline = time.monotonic() + 120
            while len(alive) < n and time.monotonic() < deadline:
                time.sleep(0.05)
            if len(alive) < n:
                raise SystemExit(f"only {len(alive)} of {n} agents came up in 120 s")
            payload = b"x" * 200
            t0 = time.perf_counter()
            for _ in range(ticks):
                with lock:
                    got[0] = 0
                    done.clear()
                for p in pubs:
                    p.put(payload)
                if not done.wait(10):
                    raise SystemExit(f"a tick timed out with {got[0]} of {n} replies")
            return ticks / (time.perf_counter() - t0)
        finally:
            for p in procs:
                p.kill()
            for p in procs:
                p.wait(timeout=10)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--agents", type=int, default=60)
    ap.add_argument("--ticks", type=int, default=1000)
    ap.add_argument("--mode", choices=["asyncio", "callback"], default="asyncio")
    ap.add_argument("--agent", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--endpoint", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.agent is not None:
        agent(a.agent, a.endpoint, a.mode)
        return 0
    if a.agents < 1 or a.ticks < 1:
        ap.error("--agents and --ticks must be at least 1")
    rate = router(a.agents, a.ticks, a.mode)
    print(f"{a.mode} echo, {a.agents} agents: {rate:.1f} ticks/s "
          f"({1000.0 / rate:.2f} ms/tick)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
