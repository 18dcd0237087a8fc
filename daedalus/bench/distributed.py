"""Benchmark of the distributed lockstep: real world, real agent processes, real Zenoh.

For each agent count, alternately, in one run: the full run (corridor physics,
perception through the medium, the mind in every agent), the floor (the same lockstep
with no-op agents: the world sends empty perceptions and integrates nothing), and the
two thinnest-agent echo floors of :mod:`daedalus.bench.echo_floor` (one router, N echo
agent processes answering from asyncio, or from inside the Zenoh callback). Alternating
keeps a shared, noisy machine from favouring one side; medians are reported, with the
ratios ``full / bare``, ``full / asyncio echo`` and ``full / callback echo`` (1.0 = no
cost above that floor), all from the same run.
"""

from __future__ import annotations

import asyncio
import statistics
import time
from pathlib import Path

import numpy as np


def _rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


async def _one(n: int, bare: bool, ticks: int, seed: int, with_latency: bool = False,
               host: str = "127.0.0.1", wrap=None):
    from agents import params
    from agents.protocol.transport import free_port
    from daedalus.launcher import Launcher
    from observer.batch import env_seeds
    from world import scenario
    from world.process import World, WorldOptions

    sc = scenario.load("corridor", robots_count=n)
    rules = params.load("lj")
    listen = f"tcp/{host}:{free_port(host)}"
    run = f"bench{n}{'b' if bare else 'f'}"
    world = World(WorldOptions(
        scenario=sc, run=run, seed=env_seeds(seed, 1)[0],
        rules=np.broadcast_to(rules, (n, rules.size)).copy(), listen=listen, expected=n,
        join_timeout=180.0, deadline=5.0, max_ticks=ticks, bare=bare))
    task = asyncio.ensure_future(world.run_async())
    await asyncio.wait({task, asyncio.ensure_future(world.ready.wait())},
                       return_when=asyncio.FIRST_COMPLETED)
    la = Launcher(list(range(n)), listen, run, extra=["--noop"] if bare else [], wrap=wrap)
    await la.start()
    rss: list[float] = []
    deadline = time.monotonic() + 600
    while not task.done() and time.monotonic() < deadline:
        await asyncio.wait({task}, timeout=0.2)
        if not rss and world.stats.ticks >= ticks // 2:
            rss = [r for r in (_rss_mb(ap.proc.pid) for ap in la.procs.values()) if r]
    if not task.done():
        world.request_stop("bench timeout")
    stats = await task
    if not await la.wait(30):
        await la.stop()
    if with_latency:
        return stats.mean_tick_rate, rss, np.array(world.latencies)
    return stats.mean_tick_rate, rss


def bench_distributed(counts=(20, 60, 100), ticks: int = 300, repeats: int = 2, seed: int = 1,
                      report=print) -> dict:
    from daedalus.bench.echo_floor import router

    rows = []
    for n in counts:
        full, bare, echo, cb, rss = [], [], [], [], []
        for _ in range(repeats):
            b_rate, _ = asyncio.run(_one(n, True, ticks, seed))
            f_rate, f_rss = asyncio.run(_one(n, False, ticks, seed))
            e_rate = router(n, ticks, "asyncio")
            c_rate = router(n, ticks, "callback")
            bare.append(b_rate)
            full.append(f_rate)
            echo.append(e_rate)
            cb.append(c_rate)
            rss += f_rss
            report(f"{n} agents: full {f_rate:.1f} ticks/s, bare {b_rate:.1f}, asyncio echo "
                   f"{e_rate:.1f}, callback echo {c_rate:.1f}")
        med = {k: statistics.median(v) for k, v in
               (("full", full), ("bare", bare), ("asyncio_echo", echo), ("callback_echo", cb))}
        row = {
            "agents": n, "ticks": ticks, "repeats": repeats,
            "ticks_per_s": med["full"], "bare_ticks_per_s": med["bare"],
            "asyncio_echo_ticks_per_s": med["asyncio_echo"],
            "callback_echo_ticks_per_s": med["callback_echo"],
            "samples": {"full": full, "bare": bare, "asyncio_echo": echo, "callback_echo": cb},
            "ratios": {"full/bare": med["full"] / med["bare"],
                       "full/asyncio_echo": med["full"] / med["asyncio_echo"],
                       "full/callback_echo": med["full"] / med["callback_echo"]},
            "ratio": med["bare"] / med["full"],  # bare / full, as before
            "agent_rss_mb_median": statistics.median(rss) if rss else None,
            "agent_rss_mb_max": max(rss) if rss else None,
        }
        rows.append(row)
        r = row["ratios"]
        report(f"{n} agents (median of {repeats}): full {med['full']:.1f} ticks/s, bare "
               f"{med['bare']:.1f}, asyncio echo {med['asyncio_echo']:.1f}, callback echo "
               f"{med['callback_echo']:.1f}; full/bare {r['full/bare']:.2f}, full/asyncio echo "
               f"{r['full/asyncio_echo']:.2f}, full/callback echo "
               f"{r['full/callback_echo']:.2f}; agent RSS median "
               f"{row['agent_rss_mb_median'] or 0:.1f} MB, "
               f"max {row['agent_rss_mb_max'] or 0:.1f} MB")
    return {"timing": f"median of {repeats} alternated rounds (bare, full, asyncio echo, "
                      "callback echo)", "runs": rows}


def bench_scale(counts=(50, 100, 200), ticks: int = 200, seed: int = 1, report=print,
                host: str = "127.0.0.1", agent_netns: list[str] | None = None) -> dict:
    """As many agent processes as the machine holds: ticks/s, the round trip from a
    perception's publication to its action's arrival (percentiles), agent RSS.

    ``agent_netns``: network namespaces the agents are spread over (round robin), the
    world listening on ``host`` (its address in its own namespace): every message then
    crosses veths and a bridge, as between machines."""
    wrap = None
    if agent_netns:
        def wrap(k, cmd):
            return ["ip", "netns", "exec", agent_netns[k % len(agent_netns)], *cmd]
    rows = []
    for n in counts:
        t0 = time.monotonic()
        rate, rss, lat = asyncio.run(_one(n, False, ticks, seed, with_latency=True,
                                          host=host, wrap=wrap))
        ms = lat * 1000.0
        row = {"agents": n, "ticks": ticks, "ticks_per_s": rate,
               "latency_ms": {p: float(np.percentile(ms, p)) if ms.size else None
                              for p in (50, 90, 99)},
               "latency_ms_max": float(ms.max()) if ms.size else None,
               "agent_rss_mb_median": statistics.median(rss) if rss else None,
               "wall_s": round(time.monotonic() - t0, 1)}
        rows.append(row)
        lm = row["latency_ms"]
        report(f"{n} agents: {rate:.1f} ticks/s; perception->action p50 {lm[50]:.1f} ms, "
               f"p90 {lm[90]:.1f} ms, p99 {lm[99]:.1f} ms; agent RSS median "
               f"{row['agent_rss_mb_median'] or 0:.1f} MB ({row['wall_s']} s)")
    return {"runs": rows}
