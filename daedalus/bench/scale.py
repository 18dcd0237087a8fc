"""``daedalus bench scale``: many robots in agent processes, beside the batch engine.

For each robot count: one lockstep run of the ``swarm`` scenario (1,000 robots on an
open field by default) with ``per_process`` robots per agent process (hosts, one Zenoh
session and one message per tick each way; every robot's mind in an agent process, none
in the world), then the batch engine (kernel) on the same scenario, seed and rules for
the same ticks, in the same run. Reported: ticks/s of both and their ratio, the world's
serial part per tick (p50, ms, and its pieces), agent RSS per robot (MB: the processes'
RSS at half way over their robots), the perception -> action latency percentiles, per
tick and per robot, and with ``rate`` (real time) the share of ticks in which every
robot's action arrived before the deadline and how many actions coasted.
"""

from __future__ import annotations

import asyncio
import time

import numpy as np

from daedalus.bench.distributed import _serial_ms, run_world

DEFAULT_PER_PROCESS = 100
PERCENTILES = (50, 90, 99)


def _pct(values_s: np.ndarray) -> dict:
    ms = np.asarray(values_s) * 1e3
    return {str(p): float(np.percentile(ms, p)) if ms.size else None for p in PERCENTILES}


def _per_robot(lat: list[np.ndarray]) -> dict:
    """Over robots: the distribution of each robot's own p50 and p99 latency (ms)."""
    p50 = np.array([np.percentile(x, 50) for x in lat if x.size]) * 1e3
    p99 = np.array([np.percentile(x, 99) for x in lat if x.size]) * 1e3
    if not p50.size:
        return {}
    return {"robots_heard": int(p50.size),
            "p50_of_robot_p50": float(np.median(p50)), "max_of_robot_p50": float(p50.max()),
            "p50_of_robot_p99": float(np.median(p99)), "max_of_robot_p99": float(p99.max())}


def batch_rate(n: int, ticks: int, seed: int, scenario_name: str) -> float:
    """Ticks/s of the batch engine (kernel, one environment) on the same world."""
    from agents import params
    from observer.batch import env_seeds
    from world import scenario
    from world.engine import BatchEngine

    sc = scenario.load(scenario_name, robots_count=n)
    eng = BatchEngine(sc, env_seeds(seed, 1), params.load("lj"), mode="kernel")
    # untimed: compiles, buffers, and the engine's first choice of step (world.kernel.choice
    # tries one thread and every thread, each compiled at its first use)
    t = time.perf_counter()
    while True:
        eng.step()
        choice = eng.kernel_choice()
        if (choice is None or not choice["measuring"]) and time.perf_counter() - t > 0.5:
            break
    t = time.perf_counter()
    for _ in range(ticks):
        eng.step()
    return ticks / (time.perf_counter() - t)


def bench_scale(robots=(1000,), per_process=(DEFAULT_PER_PROCESS,), ticks: int = 100,
                seed: int = 1, report=print, host: str = "127.0.0.1",
                agent_netns: list[str] | None = None, rate: float | None = None,
                scenario_name: str = "swarm", tick_thread: str = "callback",
                nice: int = 0) -> dict:
    """One row per robot count and robots-per-process value (``per_process``: ints).
    ``agent_netns``: namespaces the agent processes are spread over (round robin by
    process), the world listening on ``host`` in its own: every message crosses veths
    and a bridge, as between machines. ``nice``: the agent processes' CPU priority
    lowered by this much (the world keeps its own)."""
    if isinstance(per_process, int):
        per_process = (per_process,)
    wrap = None
    if agent_netns:
        order = {}

        def wrap(k, cmd):
            i = order.setdefault(k, len(order))
            return ["ip", "netns", "exec", agent_netns[i % len(agent_netns)], *cmd]
    from daedalus.bench.costs import tick_costs

    rows = []
    costs = {n: tick_costs(n, scenario_name) for n in robots}
    for n, want in [(n, k) for n in robots for k in per_process]:
        t0 = time.monotonic()
        k = min(want, n)
        r = asyncio.run(run_world(n, ticks=ticks, seed=seed, scenario_name=scenario_name,
                                  per_process=k, tick_thread=tick_thread, rate=rate,
                                  host=host, wrap=wrap, nice=nice))
        b_rate = batch_rate(n, ticks, seed, scenario_name)
        rss = r["rss"]
        row = {
            "robots": n, "agents": n, "processes": r["processes"], "per_process": k,
            "agent_nice": nice,
            "scenario": scenario_name, "ticks": ticks, "ticks_done": r["ticks"],
            "joined": r["joined"], "join_s": r["join_s"], "deaths": r["deaths"],
            "rejoins": r["rejoins"],
            "rate_hz": rate, "ticks_per_s": r["rate"], "batch_ticks_per_s": b_rate,
            "distributed/batch": r["rate"] / b_rate if b_rate else None,
            "world_serial_ms_p50": _serial_ms(r["serial"]).get("total"),
            "world_serial_ms": _serial_ms(r["serial"]),
            "rss_mb_per_robot": sum(rss) / n if len(rss) == r["processes"] else None,
            "agent_rss_mb_per_process": float(np.median(rss)) if rss else None,
            "world_rss_mb": r["world_rss_mb"],
            "latency_ms": _pct(r["latencies"]),
            "latency_ms_max": float(r["latencies"].max() * 1e3) if r["latencies"].size else None,
            "latency_per_robot_ms": _per_robot(r["robot_latencies"]),
            "complete_ticks": r["complete"], "coasted_actions": r["coasted"],
            "world_overruns": r["overruns"],
            "complete_share": r["complete"] / r["ticks"] if r["ticks"] else None,
            "cpu_per_tick": r["cpu"], "costs": costs[n],
            "wall_s": round(time.monotonic() - t0, 1),
            "early_exits": r["early_exits"],
        }
        rows.append(row)
        for e in r["early_exits"]:  # a process that left mid-run: why, in its own words
            report(f"the process of robot {e['first_id']} exited with {e['code']} during the "
                   f"run: {e['reason'] or '(nothing on stderr)'}")
        lm = row["latency_ms"]
        joined_in = f" in {r['join_s']:.0f} s" if r["join_s"] is not None else ""
        report(f"{n} robots in {row['processes']} processes, {r['joined']} joined{joined_in}: "
               f"{r['rate']:.1f} ticks/s (batch "
               f"engine {b_rate:.1f}); world serial p50 {row['world_serial_ms_p50'] or 0:.1f} "
               f"ms; RSS {row['rss_mb_per_robot'] or 0:.2f} MB/robot; latency p50 {lm['50']} "
               f"ms p99 {lm['99']} ms; complete ticks {r['complete']}/{r['ticks']} "
               f"({row['wall_s']} s)")
    return {"runs": rows}
