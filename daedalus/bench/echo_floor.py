"""The thinnest possible lockstep over Zenoh: how fast can N agent processes answer at all?

One router (this process) publishes a fixed payload to N per-agent keys and waits for
N replies; each agent is a Zenoh client process whose subscriber callback either hands
the payload to asyncio, which puts the reply (mode ``asyncio``, the shape of
``daedalus agent``), or puts the reply from inside the callback (mode ``callback``,
which the design rules out). No decoding, no physics, no mind, no numpy: whatever
``daedalus bench distributed`` measures can only be slower than this.

Used by ``daedalus bench distributed`` (beside the full and the bare world, in the same
run) and by the script ``benchmarks/zenoh_echo_floor.py``. The agents run as
``python -m daedalus.bench.echo_floor --agent K --endpoint E --mode M``. Scouting off,
every wait bounded; the agents are killed on exit.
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
from pathlib import Path

MODES = ("asyncio", "callback")
PAYLOAD = b"x" * 200
ROOT = Path(__file__).resolve().parents[2]


class EchoFloorError(RuntimeError):
    """The agents did not come up, or a tick got fewer replies than agents in time."""


def _config(mode: str, listen: str | None = None, connect: str | None = None):
    import zenoh

    cfg = zenoh.Config()
    cfg.insert_json5("mode", json.dumps(mode))
    cfg.insert_json5("scouting/multicast/enabled", "false")
    cfg.insert_json5("scouting/gossip/enabled", "false")
    cfg.insert_json5("listen/endpoints", json.dumps([listen] if listen else []))
    if connect:
        cfg.insert_json5("connect/endpoints", json.dumps([connect]))
    return cfg


PARENT_POLL_S = 0.5  # s between an echo agent's checks that its router is alive


def _orphaned(parent: int | None) -> bool:
    """The router process that started this agent is gone (the agent was re-parented)."""
    return parent is not None and os.getppid() != parent


def agent(k: int, endpoint: str, mode: str, lifetime: float = 3600.0,
          parent: int | None = None) -> None:
    """One echo agent: answer every payload on ``echo/p/K`` on ``echo/a/K``, until
    ``lifetime`` s have passed or the router process ``parent`` is gone (a router killed
    with SIGKILL cannot kill its agents)."""
    import zenoh

    end = time.monotonic() + lifetime
    with zenoh.open(_config("client", connect=endpoint)) as s:
        pub = s.declare_publisher(f"echo/a/{k}",
                                  congestion_control=zenoh.CongestionControl.BLOCK)
        if mode == "callback":
            s.declare_subscriber(f"echo/p/{k}", lambda smp: pub.put(smp.payload.to_bytes()))
            s.liveliness().declare_token(f"echo/alive/{k}")
            while time.monotonic() < end and not _orphaned(parent):
                time.sleep(PARENT_POLL_S)
            return

        async def main() -> None:
            loop = asyncio.get_running_loop()

            def callback(smp) -> None:
                loop.call_soon_threadsafe(pub.put, smp.payload.to_bytes())

            s.declare_subscriber(f"echo/p/{k}", callback)
            s.liveliness().declare_token(f"echo/alive/{k}")
            while time.monotonic() < end and not _orphaned(parent):
                await asyncio.sleep(PARENT_POLL_S)

        asyncio.run(main())


def agent_command(k: int, endpoint: str, mode: str) -> list[str]:
    return [sys.executable, "-m", "daedalus.bench.echo_floor", "--agent", str(k),
            "--endpoint", endpoint, "--mode", mode, "--parent-pid", str(os.getpid())]


def _cpu_s(pid: int) -> float:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def router(n: int, ticks: int, mode: str, host: str = "127.0.0.1",
           join_timeout: float = 120.0, tick_timeout: float = 10.0,
           cpu: dict | None = None) -> float:
    """Start ``n`` echo agents in ``mode``, run ``ticks`` lockstep ticks; ticks/s.

    ``cpu``: filled with the CPU milliseconds per tick of the agents (all together) and
    of this router process over the timed ticks."""
    import zenoh

    from agents.protocol.transport import AGENT_ENV, free_port

    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    endpoint = f"tcp/{host}:{free_port(host)}"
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
        path = os.environ.get("PYTHONPATH")
        env = {**os.environ, **AGENT_ENV,
               "PYTHONPATH": str(ROOT) + (os.pathsep + path if path else "")}
        procs = [subprocess.Popen(agent_command(k, endpoint, mode), env=env,
                                  stdin=subprocess.DEVNULL) for k in range(n)]
        try:
            deadline = time.monotonic() + join_timeout
            while len(alive) < n and time.monotonic() < deadline:
                if any(p.poll() is not None for p in procs):
                    raise EchoFloorError("an echo agent exited before the run")
                time.sleep(0.05)
            if len(alive) < n:
                raise EchoFloorError(f"only {len(alive)} of {n} echo agents came up in "
                                     f"{join_timeout:.0f} s")
            c0 = sum(_cpu_s(p.pid) for p in procs), _cpu_s(os.getpid())
            t0 = time.perf_counter()
            for _ in range(ticks):
                with lock:
                    got[0] = 0
                    done.clear()
                for p in pubs:
                    p.put(PAYLOAD)
                if not done.wait(tick_timeout):
                    raise EchoFloorError(f"a tick timed out with {got[0]} of {n} replies")
            wall = time.perf_counter() - t0
            if cpu is not None:
                c1 = sum(_cpu_s(p.pid) for p in procs), _cpu_s(os.getpid())
                cpu.update(agents_cpu_ms=(c1[0] - c0[0]) / ticks * 1e3,
                           world_cpu_ms=(c1[1] - c0[1]) / ticks * 1e3,
                           wall_ms=wall / ticks * 1e3)
            return ticks / wall
        finally:
            for p in procs:
                p.kill()
            for p in procs:
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    pass


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    ap.add_argument("--agents", type=int, default=60)
    ap.add_argument("--ticks", type=int, default=1000)
    ap.add_argument("--mode", choices=list(MODES), default="asyncio")
    ap.add_argument("--agent", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--endpoint", help=argparse.SUPPRESS)
    ap.add_argument("--parent-pid", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.agent is not None:
        agent(a.agent, a.endpoint, a.mode, parent=a.parent_pid)
        return 0
    if a.agents < 1 or a.ticks < 1:
        ap.error("--agents and --ticks must be at least 1")
    try:
        rate = router(a.agents, a.ticks, a.mode)
    except EchoFloorError as exc:
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 1
    print(f"{a.mode} echo, {a.agents} agents: {rate:.1f} ticks/s "
          f"({1000.0 / rate:.2f} ms/tick)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
