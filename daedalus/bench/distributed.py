"""Benchmark of the distributed lockstep: real world, real agent processes, real Zenoh.

For each agent count, alternately, in one run: the full run (corridor physics,
perception through the medium, the mind in every agent), the floor (the same lockstep
with no-op agents: the world sends empty perceptions and integrates nothing), and the
two thinnest-agent echo floors of :mod:`daedalus.bench.echo_floor` (one router, N echo
agent processes answering from asyncio, or from inside the Zenoh callback). Alternating
keeps a shared, noisy machine from favouring one side; medians are reported, with the
ratios ``full / bare``, ``full / asyncio echo`` and ``full / callback echo`` (1.0 = no
cost above that floor), all from the same run. ``full / callback echo`` and ``secure /
open`` are also taken round by round (``paired_ratios``: each round's two runs are
neighbours), with their median and standard error.
"""

from __future__ import annotations

import asyncio
import os
import statistics
import time
from pathlib import Path

import numpy as np

from agents.tick_profile import PROFILE_ENV, read_profiles


def _rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def _rss_total_mb(pid: int) -> float | None:
    """RSS of an agent process (an ``ip netns exec`` wrapper execs: the pid is the
    agent's)."""
    return _rss_mb(pid)


_TICK_S = os.sysconf("SC_CLK_TCK")
WARM_UP_TICKS = 20  # the untimed full run before the rounds (its first tick loads kernels)
JOIN_WINDOW_S = 180.0  # s: how long the world waits for its agents, and they for it


def _cpu_s(pid: int) -> float | None:
    """User + system CPU seconds of ``pid`` (all its threads), from /proc."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / _TICK_S
    except (OSError, IndexError, ValueError):
        return None


def _threads_cpu_s(pid: int) -> dict[str, float]:
    """CPU seconds of ``pid``'s threads by thread name (Zenoh names its runtime threads
    rx-0, tx-0, ...; Python threads are "python"), numbers dropped: rx-3 counts as rx;
    and under ``"wakeups"`` the context switches of all its threads (voluntary: a thread
    went to sleep and was woken; involuntary: it was preempted)."""
    out: dict[str, float] = {"wakeups": 0.0}
    try:
        tasks = list(Path(f"/proc/{pid}/task").iterdir())
    except OSError:
        return out
    for t in tasks:
        try:
            name = (t / "comm").read_text().strip().split("-")[0]
            # schedstat's run time is in ns: stat's utime + stime count 10-ms clock
            # ticks, which miscounted each thread of a sampling window by up to a tick
            # (tens of microseconds per robot per tick over 150 ticks)
            run_ns = int((t / "schedstat").read_text().split()[0])
            status = (t / "status").read_text().splitlines()
        except (OSError, IndexError, ValueError):
            continue
        out[name] = out.get(name, 0.0) + run_ns / 1e9
        out["wakeups"] += sum(int(line.split()[1]) for line in status
                              if line.startswith(("voluntary_ctxt", "nonvoluntary_ctxt")))
    return out


def _cpu_sample(world, pids: list[int]) -> tuple:
    """(tick, monotonic s, CPU s of the agent processes, CPU s of this process, CPU s of
    the agents' threads by name)."""
    threads: dict[str, float] = {}
    for p in pids:
        for name, c in _threads_cpu_s(p).items():
            threads[name] = threads.get(name, 0.0) + c
    agents = sum(c for c in (_cpu_s(p) for p in pids) if c is not None)
    return world.stats.ticks, time.monotonic(), agents, _cpu_s(os.getpid()) or 0.0, threads


def _cpu_per_tick(a, b, robots: int) -> dict | None:
    """CPU milliseconds per tick between two samples: agents, world (this process), and
    the wall time per tick (times the cores: the CPU the machine had); the agents' CPU
    per robot per tick by thread name (microseconds)."""
    ticks = b[0] - a[0]
    if ticks <= 0:
        return None
    wall = (b[1] - a[1]) / ticks * 1e3
    per = {name: (c - a[4].get(name, 0.0)) / ticks / robots * 1e6 for name, c in b[4].items()
           if name != "wakeups"}
    wakeups = (b[4].get("wakeups", 0.0) - a[4].get("wakeups", 0.0)) / ticks / robots
    return {"agent_context_switches_per_robot": wakeups, "ticks": ticks,
            "agents_cpu_ms": (b[2] - a[2]) / ticks * 1e3,
            "world_cpu_ms": (b[3] - a[3]) / ticks * 1e3, "wall_ms": wall,
            "cores": os.cpu_count(), "machine_cpu_ms": wall * (os.cpu_count() or 1),
            "agent_threads_us_per_robot": {k: v for k, v in sorted(per.items()) if v > 0}}


async def run_world(n: int, *, bare: bool = False, ticks: int = 300, seed: int = 1,
                    scenario_name: str = "corridor", per_process: int = 1,
                    tick_thread: str = "callback", rate: float | None = None,
                    host: str = "127.0.0.1", wrap=None, secure: bool = False,
                    profile: bool = False, nice: int = 0) -> dict:
    """One lockstep run of ``n`` robots in agent processes of ``per_process`` robots each:
    ticks/s, the agents' RSS (per process, MB, sampled at half way), the world's serial
    part per tick and the perception -> action latencies (s), per tick and per robot.
    ``secure``: as ``daedalus run`` runs by default (fresh credentials, usrpwd + the
    run's ACL on the router, each agent its own login); else open. ``profile``: the
    agents time their ticks' parts in situ (``agents.tick_profile``), returned as
    ``tick_profile``."""
    from agents import params
    from agents.protocol.transport import free_port
    from daedalus.launcher import Launcher
    from observer.batch import env_seeds
    from world import scenario
    from world.process import World, WorldOptions

    sc = scenario.load(scenario_name, robots_count=n)
    rules = params.load("lj")
    listen = f"tcp/{host}:{free_port(host)}"
    run = f"bench{n}{'b' if bare else 'f'}"
    processes = -(-n // per_process)
    creds = _credentials(n, run, listen, per_process) if secure else None
    login = {"config_file": str(creds.router_config)} if creds else {}
    world = World(WorldOptions(
        scenario=sc, run=run, seed=env_seeds(seed, 1)[0],
        rules=np.broadcast_to(rules, (n, rules.size)).copy(), listen=listen, expected=n,
        join_timeout=JOIN_WINDOW_S, deadline=5.0 if rate is None else 1.0, max_ticks=ticks,
        bare=bare, rate=rate, sessions=processes + 8, zenoh_kwargs=login,
        security=creds.security if creds else "open"))
    task = asyncio.ensure_future(world.run_async())
    await asyncio.wait({task, asyncio.ensure_future(world.ready.wait())},
                       return_when=asyncio.FIRST_COMPLETED)
    # the compiled plain tick loaded before the join: the steady state a run's agents
    # reach a few seconds after joining (agents.tick_compiled), from the first tick
    # the agents look for the world as long as it waits for them: at 10,000 robots the
    # router answers no liveliness query for the first tens of seconds of the joins
    extra = (["--noop"] if bare else ["--tick-kernel", "compiled"]) + [
        "--tick-thread", tick_thread, "--join-timeout", f"{JOIN_WINDOW_S:g}"]
    early: dict[int, int] = {}  # processes that failed while the world ran: id -> code
    la = Launcher(list(range(n)), listen, run, extra=extra, wrap=wrap, per_process=per_process,
                  credentials=creds, nice=nice, on_exit=_failures_while(task, early))
    folder = _profile_folder(profile)
    t_launch = time.monotonic()
    try:
        await la.start()
    finally:
        os.environ.pop(PROFILE_ENV, None)
    rss, cpu = await _sample_while(task, world, la, ticks)
    if not task.done():
        world.request_stop("bench timeout")
    stats = await task
    if not await la.wait(30):
        await la.stop()
    tick_profile = _read_profile_folder(folder)
    if creds is not None:
        import shutil

        shutil.rmtree(creds.dir.parent, ignore_errors=True)
    serial = np.array(world.serial) if world.serial else np.zeros((0, 3))
    return {"rate": stats.mean_tick_rate, "rss": rss, "processes": processes,
            "latencies": np.array(world.latencies), "serial": serial,
            "robot_latencies": [np.array(d) for d in world.robot_latencies],
            "ticks": stats.ticks, "complete": stats.complete, "coasted": stats.coasted,
            "overruns": stats.overruns, "joined": int(stats.joins),
            # robots declared dead (lease or silent) in the run, and rejoins after one
            "deaths": int(stats.deaths), "rejoins": int(stats.rejoins),
            "world_rss_mb": _rss_mb(os.getpid()), "tick_profile": tick_profile,
            # s from starting the agents to the first tick (every robot joined and routed)
            "join_s": world.stats.started - t_launch if world.stats.started else None,
            "cpu": _cpu_per_tick(*cpu, n) if len(cpu) == 2 else None,
            "early_exits": [{"first_id": k, "code": code, "reason": la.procs[k].reason}
                            for k, code in sorted(early.items())]}


async def _sample_while(task, world, la, ticks: int) -> tuple[list[float], list[tuple]]:
    """While the world runs (at most 600 s): the agents' RSS (MB) at half way, and CPU
    samples at a quarter and three quarters of the ``ticks``."""
    rss: list[float] = []
    cpu: list[tuple] = []
    pids = [ap.proc.pid for ap in la.procs.values()]
    deadline = time.monotonic() + 600
    while not task.done() and time.monotonic() < deadline:
        await asyncio.wait({task}, timeout=0.05)
        done = world.stats.ticks
        if not rss and done >= ticks // 2:
            rss = [r for r in (_rss_total_mb(ap.proc.pid) for ap in la.procs.values()) if r]
        if len(cpu) == 0 and done >= ticks // 4 or len(cpu) == 1 and done >= 3 * ticks // 4:
            cpu.append(_cpu_sample(world, pids))
    return rss, cpu


def _failures_while(task, early: dict[int, int]):
    """A launcher's ``on_exit`` that notes into ``early`` (id -> exit code) every
    process that fails while ``task`` (the world) still runs."""
    def failed(k: int, code: int) -> None:
        if code and not task.done():
            early.setdefault(k, code)

    return failed


def _credentials(n: int, run: str, listen: str, per_process: int):
    """Fresh credentials for a secured run, as ``daedalus run`` makes them."""
    import tempfile

    from agents.host import host_name
    from daedalus.launcher import chunks
    from daedalus.security import credentials

    groups = ({host_name(g): g for g in chunks(list(range(n)), per_process)}
              if per_process > 1 else {})
    return credentials.create(Path(tempfile.mkdtemp(prefix="daedalus-bench-")), run,
                              range(n), listen=listen, groups=groups)


def _profile_folder(profile: bool) -> Path | None:
    """A fresh folder for the agents' tick profiles, named in the environment the
    launcher hands them (taken out again once they started); None if not profiling."""
    if not profile:
        return None
    import tempfile

    folder = Path(tempfile.mkdtemp(prefix="daedalus-tick-profile-"))
    os.environ[PROFILE_ENV] = str(folder)
    return folder


def _read_profile_folder(folder: Path | None) -> dict | None:
    if folder is None:
        return None
    import shutil

    try:
        return read_profiles(folder)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


async def _one(n: int, bare: bool, ticks: int, seed: int, tick_thread: str = "callback",
               profile: bool = False):
    return await run_world(n, bare=bare, ticks=ticks, seed=seed, tick_thread=tick_thread,
                           profile=profile)


def _serial_ms(serial: np.ndarray) -> dict:
    """Medians (ms) of the world's serial part per tick, and of its three pieces."""
    if not len(serial):
        return {}
    ms = serial * 1e3
    return {"publish": float(np.median(ms[:, 0])), "action_decode": float(np.median(ms[:, 1])),
            "integrate": float(np.median(ms[:, 2])), "total": float(np.median(ms.sum(axis=1)))}


def _round(n, ticks, seed, host_size, runs, echo_cpu) -> dict:
    """One round for ``n`` agents: every variant once, its rate appended to ``runs``;
    the full run's measurement (rss, serial part, cpu)."""
    from daedalus.bench.echo_floor import router

    e_cpu, c_cpu = {}, {}
    runs["bare"].append(asyncio.run(_one(n, True, ticks, seed))["rate"])
    # the callback echo, the full run and the secured run back to back: the pairs of
    # PAIRED are each taken minutes apart at most, on a machine whose speed drifts
    runs["callback_echo"].append(router(n, ticks, "callback", cpu=c_cpu))
    full = asyncio.run(_one(n, False, ticks, seed))
    runs["full"].append(full["rate"])
    runs["secure"].append(asyncio.run(run_world(n, ticks=ticks, seed=seed, secure=True))["rate"])
    runs["full_asyncio"].append(asyncio.run(_one(n, False, ticks, seed,
                                                 tick_thread="asyncio"))["rate"])
    runs["hosts"].append(asyncio.run(run_world(n, ticks=ticks, seed=seed,
                                               per_process=host_size))["rate"])
    runs["asyncio_echo"].append(router(n, ticks, "asyncio", cpu=e_cpu))
    echo_cpu.append({"asyncio": e_cpu, "callback": c_cpu})
    return full


# ratios also taken round by round (numerator, denominator): the two runs of a pair are
# neighbours in a round, so a machine that drifts between rounds moves both
PAIRED = {"full/callback_echo": ("full", "callback_echo"), "secure/open": ("secure", "full")}


def per_round(num: list[float], den: list[float]) -> dict:
    """The ratio ``num[i] / den[i]`` of each round, with their median, mean and the
    mean's standard error (None for one round)."""
    if len(num) != len(den) or not num:
        raise ValueError(f"per_round needs two equal, non-empty lists, got {len(num)} "
                         f"and {len(den)}")
    # lazy: the experiment layer loads the engine, which a bench run loads anyway
    from observer.experiments.layer import mean_se

    r = [a / b for a, b in zip(num, den)]
    mean, se = mean_se(r)
    return {"rounds": r, "median": statistics.median(r), "mean": mean, "se": se}


def _row(n, ticks, repeats, host_size, runs, rss, serial, cpu, echo_cpu, costs) -> dict:
    """One agent count's row: medians of the rounds, their ratios, memory, CPU, costs."""
    med = {k: statistics.median(v) for k, v in runs.items()}
    return {
        "agents": n, "ticks": ticks, "repeats": repeats,
        "ticks_per_s": med["full"], "asyncio_tick_ticks_per_s": med["full_asyncio"],
        # the same full run secured as daedalus run secures it by default
        "secure_ticks_per_s": med["secure"],
        # the same robots in hosts of host_size (daedalus launch --per-process)
        "host_ticks_per_s": med["hosts"], "host_per_process": host_size,
        "bare_ticks_per_s": med["bare"],
        "echo_asyncio_ticks_per_s": med["asyncio_echo"],
        "echo_callback_ticks_per_s": med["callback_echo"],
        # the names of the first artifacts, kept for the README's tables
        "asyncio_echo_ticks_per_s": med["asyncio_echo"],
        "callback_echo_ticks_per_s": med["callback_echo"],
        "samples": runs,
        "ratios": {"full/bare": med["full"] / med["bare"],
                   "secure/open": med["secure"] / med["full"],
                   "full/asyncio_echo": med["full"] / med["asyncio_echo"],
                   "full/callback_echo": med["full"] / med["callback_echo"],
                   "callback_tick/asyncio_tick": med["full"] / med["full_asyncio"],
                   "hosts/callback_echo": med["hosts"] / med["callback_echo"]},
        # the same ratios round by round (PAIRED): steadier than the ratio of medians
        # when the machine's speed drifts between rounds
        "paired_ratios": {k: per_round(runs[a], runs[b]) for k, (a, b) in PAIRED.items()},
        "ratio": med["bare"] / med["full"],  # bare / full, as before
        "agent_rss_mb": max(rss) if rss else None,
        "agent_rss_mb_median": statistics.median(rss) if rss else None,
        "agent_rss_mb_max": max(rss) if rss else None,
        "world_serial_ms": _serial_ms(np.concatenate(serial)),
        "cpu_per_tick": cpu, "echo_cpu_per_tick": echo_cpu,
        "tick_ms": 1e3 / med["full"] if med["full"] else None,
        "costs": costs,
    }


def bench_distributed(counts=(20, 60, 100), ticks: int = 300, repeats: int = 2, seed: int = 1,
                      report=print, host_size: int = 50) -> dict:
    """Per agent count, ``repeats`` alternated rounds of: the bare world, the full run
    with the tick on the callback thread (the default), the full run with the tick on
    the asyncio loop, both echo floors, and the same robots in hosts of ``host_size``
    (one process and one message each way per host); medians, ratios, agent RSS, the
    world's serial part, CPU per tick, and where a tick's time goes: timed hot in one
    process (``daedalus.bench.costs``) and in situ, by the agents of one more full run
    (``agents.tick_profile``)."""
    from daedalus.bench.costs import tick_costs

    rows = []
    # untimed: the first full world of this process loads its compiled kernels at its
    # first tick (about half a second here), which a 300-tick round of the first count
    # would otherwise carry and the later rounds not
    asyncio.run(_one(min(counts), False, WARM_UP_TICKS, seed))
    for n in counts:
        runs = {k: [] for k in ("full", "secure", "full_asyncio", "bare", "asyncio_echo",
                                "callback_echo", "hosts")}
        rss: list[float] = []
        serial, cpu, echo_cpu = [], [], []
        for _ in range(repeats):
            full = _round(n, ticks, seed, host_size, runs, echo_cpu)
            cpu.append(full["cpu"])
            rss += full["rss"]
            serial.append(full["serial"])
            report(f"{n} agents: full {runs['full'][-1]:.1f} ticks/s (secured "
                   f"{runs['secure'][-1]:.1f}; asyncio tick {runs['full_asyncio'][-1]:.1f}; "
                   f"hosts of {host_size} {runs['hosts'][-1]:.1f}), bare "
                   f"{runs['bare'][-1]:.1f}, asyncio echo {runs['asyncio_echo'][-1]:.1f}, "
                   f"callback echo {runs['callback_echo'][-1]:.1f}")
        row = _row(n, ticks, repeats, host_size, runs, rss, serial, cpu, echo_cpu,
                   tick_costs(n))
        # one more full run, its agents timing their ticks' parts (not in the medians:
        # the clocks cost a little): the same pieces as the costs', in situ
        row["agent_tick_us_in_situ"] = asyncio.run(_one(n, False, ticks, seed,
                                                        profile=True))["tick_profile"]
        rows.append(row)
        med, r = {k: statistics.median(v) for k, v in runs.items()}, row["ratios"]
        report(f"{n} agents (median of {repeats}): full {med['full']:.1f} ticks/s (secured "
               f"{med['secure']:.1f}: {r['secure/open']:.2f}x), asyncio tick "
               f"{med['full_asyncio']:.1f}, bare {med['bare']:.1f}, asyncio echo "
               f"{med['asyncio_echo']:.1f}, callback echo {med['callback_echo']:.1f}; "
               f"full/callback echo {r['full/callback_echo']:.2f} (round by round: median "
               f"{row['paired_ratios']['full/callback_echo']['median']:.2f}); world serial "
               f"{row['world_serial_ms'].get('total', 0):.2f} ms/tick; agent RSS max "
               f"{row['agent_rss_mb'] or 0:.1f} MB")
    return {"timing": f"median of {repeats} alternated rounds (bare, callback echo, full, full "
                      "secured, full with the asyncio tick, hosts, asyncio echo), after one "
                      f"untimed full run of {WARM_UP_TICKS} ticks; paired ratios round by "
                      "round", "runs": rows}
