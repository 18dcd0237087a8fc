"""The tables of ``daedalus bench distributed`` and ``daedalus bench scale`` (README.md's
"Performance" and docs/distributed.md's "Where a tick's time goes"), from their
artifacts' rows; :mod:`daedalus.tables` places them."""

from __future__ import annotations

from daedalus.table_cells import NOT_RECORDED, num


def distributed_table(raw: dict) -> list[str]:
    lines = [f"Timing: {raw.get('timing', NOT_RECORDED)}; ticks/s. The tick runs on each "
             "agent's Zenoh callback thread (full) or on its asyncio loop (asyncio tick). "
             "Full is open; secured is the same run as `daedalus run` secures it by default "
             "(usrpwd + the run's ACL, each agent its own login).", "",
             "| agents | ticks | full | secured | secured / open | asyncio tick | "
             "bare (no-op agents) | asyncio echo | "
             "callback echo | full/callback echo | full/callback echo, round by round "
             "(mean ± s.e.; median; each round) | full/asyncio echo | world serial part | "
             "agent RSS (max) | agents' CPU per tick (each round) | world's CPU per tick | "
             "the machine's (cores x wall) | same robots in hosts |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in raw.get("runs", []):
        r = row.get("ratios") or {}
        serial = (row.get("world_serial_ms") or {}).get("total")
        lines.append(
            f"| {row.get('agents')} | {row.get('ticks')} | "
            f"{num(row.get('ticks_per_s'), '.1f')} | "
            f"{num(row.get('secure_ticks_per_s'), '.1f')} | "
            f"{num(r.get('secure/open'), '.2f', 'x')} | "
            f"{num(row.get('asyncio_tick_ticks_per_s'), '.1f')} | "
            f"{num(row.get('bare_ticks_per_s'), '.1f')} | "
            f"{num(row.get('asyncio_echo_ticks_per_s'), '.1f')} | "
            f"{num(row.get('callback_echo_ticks_per_s'), '.1f')} | "
            f"{num(r.get('full/callback_echo'), '.2f')} | "
            f"{_paired(row, 'full/callback_echo')} | "
            f"{num(r.get('full/asyncio_echo'), '.2f')} | "
            f"{num(serial, '.2f', ' ms')} | "
            f"{num(row.get('agent_rss_mb', row.get('agent_rss_mb_median')), '.1f', ' MB')} | "
            f"{_cpu(row, 'agents_cpu_ms')} | {_cpu(row, 'world_cpu_ms')} | "
            f"{_cpu(row, 'machine_cpu_ms')} | {num(row.get('host_ticks_per_s'), '.1f')} "
            f"({row.get('host_per_process', NOT_RECORDED)} per process) |")
    return lines


def _paired(row: dict, key: str) -> str:
    """A ratio taken round by round: the rounds' mean ± its standard error, their median,
    and each round's value."""
    p = (row.get("paired_ratios") or {}).get(key)
    if not p:
        return NOT_RECORDED
    each = ", ".join(num(v, '.2f') for v in p["rounds"])
    se = "" if p.get("se") is None else f" ± {num(p['se'], '.2f')}"
    return f"{num(p['mean'], '.2f')}{se}; median {num(p['median'], '.2f')} ({each})"


def _per_robot(row: dict, p: str) -> str:
    r = row.get("latency_per_robot_ms") or {}
    med, worst = r.get(f"p50_of_robot_p{p}"), r.get(f"max_of_robot_p{p}")
    return f"{num(med, '.1f', ' ms')}, {num(worst, '.1f', ' ms')}"


def _cpu(row: dict, key: str) -> str:
    """A CPU-per-tick figure (ms) of every round, as measured."""
    vals = [c[key] for c in row.get("cpu_per_tick") or [] if c and key in c]
    return ", ".join(num(v, '.1f') for v in vals) + " ms" if vals else NOT_RECORDED


def _joined(row: dict) -> str:
    """Agents joined, in how long from their launch, and the deaths and rejoins the
    world recorded."""
    if "joined" not in row:
        return NOT_RECORDED
    out = num(row["joined"], "d")
    if row.get("join_s") is not None:
        out += f" in {row['join_s']:.0f} s"
    if row.get("deaths"):
        out += f"; {row['deaths']} deaths, {num(row.get('rejoins'), 'd')} rejoins"
    return out


def scale_table(raw: dict) -> list[str]:
    lines = ["Latency: from a perception's publication to its action's arrival, over every "
             "action, then per robot (each robot's own p50 and p99: the median over robots "
             "and the worst robot).", "",
             "| robots | processes | agents joined | ticks | rate | ticks/s | batch engine "
             "ticks/s | world serial p50 | RSS per robot | latency p50 | p90 | p99 | "
             "robot p50 (median, worst) | robot p99 (median, worst) | complete ticks | "
             "coasted |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in raw.get("runs", []):
        lat = row.get("latency_ms") or {}
        p = [num(lat.get(k, lat.get(int(k))), '.1f', ' ms') for k in ("50", "90", "99")]
        rate = row.get("rate_hz")
        lines.append(f"| {row.get('robots', row.get('agents'))} | "
                     f"{num(row.get('processes'), 'd')} | "
                     f"{_joined(row)} | {row.get('ticks')} | "
                     f"{'lockstep' if rate is None else num(rate, 'g', ' Hz')} | "
                     f"{num(row.get('ticks_per_s'), '.1f')} | "
                     f"{num(row.get('batch_ticks_per_s'), '.0f')} | "
                     f"{num(row.get('world_serial_ms_p50'), '.1f', ' ms')} | "
                     f"{num(row.get('rss_mb_per_robot'), '.2f', ' MB')} | "
                     f"{p[0]} | {p[1]} | {p[2]} | {_per_robot(row, '50')} | "
                     f"{_per_robot(row, '99')} | "
                     f"{num(row.get('complete_ticks'), 'd')} of "
                     f"{num(row.get('ticks_done'), 'd')} | "
                     f"{num(row.get('coasted_actions'), 'd')} |")
    return lines


def _live_cpu(row: dict) -> dict:
    """The run's CPU per tick (bench scale: one dict; bench distributed: one per round,
    the first round's)."""
    cpu = row.get("cpu_per_tick")
    if isinstance(cpu, list):
        cpu = next((c for c in cpu if c), None)
    return cpu or {}


def _costs_rows(row: dict) -> list[str]:
    costs = row["costs"]
    w, a = costs.get("world_ms") or {}, costs.get("agent_us_per_robot") or {}
    n = costs.get("robots")
    live = row.get("world_serial_ms") or {}
    cpu = _live_cpu(row)
    threads = ", ".join(f"{k} {v:.0f}" for k, v in
                        (cpu.get("agent_threads_us_per_robot") or {}).items()) or NOT_RECORDED
    return [f"| {n} | {num(row.get('processes', n), 'd')} | "
            f"{num(costs.get('neighbours_mean'), '.1f')} | "
            f"{num(w.get('visibility'), '.2f')} | {num(w.get('perceive'), '.2f')} | "
            f"{num(w.get('perception_encode'), '.2f')} | {num(w.get('action_decode'), '.2f')} | "
            f"{num(w.get('action_decode_columnar'), '.2f')} | {num(w.get('physics'), '.2f')} | "
            f"{num(w.get('serial_total'), '.2f')} | {num(live.get('total'), '.2f')} | "
            f"{num(a.get('perception_decode'), '.1f')} | {num(a.get('mind'), '.1f')} | "
            f"{num(a.get('action_encode'), '.1f')} | {threads} | "
            f"{num(cpu.get('agent_context_switches_per_robot'), '.1f')} | "
            f"{num(cpu.get('agents_cpu_ms'), '.1f')} | {num(cpu.get('wall_ms'), '.1f')} |"]


def costs_table(raw: dict) -> list[str]:
    """Where the time of a tick goes (bench distributed rows, and bench scale's costs)."""
    lines = ["World pieces in ms per tick (one robot per process sends per-robot action "
             "messages, a host one columnar bundle: both decodes are timed), agent pieces in "
             "microseconds per robot; the live columns are the run's own (the world's serial "
             "part per tick, median; the agent processes' CPU per robot per tick by thread, "
             "in microseconds, and its threads' context switches per robot per tick; their "
             "CPU and the wall time per tick, ms, between a quarter and three quarters of the "
             "run).", "",
             "| robots | processes | neighbours sensed | visibility | perceive | perception "
             "encode | action decode (per robot) | action decode (columnar) | physics | world "
             "serial (pieces, per-robot decode) | world serial (live) | agent decode | mind | "
             "encode | agent CPU per robot (live, by thread) | wake-ups per robot (live, "
             "context switches) | agents' CPU per tick (live) | wall per tick (live) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in raw.get("runs", []):
        if row.get("costs"):
            lines += _costs_rows(row)
    return lines


def in_situ_table(raw: dict) -> list[str]:
    """One agent's tick in a live run (``agents.tick_profile``) beside the same work
    timed hot in one process (``daedalus.bench.costs``), microseconds per robot."""
    lines = ["Microseconds of thread CPU per perception, median over the agents of one more "
             "full run (their clocks on); hot: the same work timed alone in one process.", "",
             "| agents | reporting | receive (live) | answer: the compiled tick and its "
             "bookkeeping (live) | put (live) | Python path: validate (hot) | controller (hot) "
             "| encode (hot) |",
             "|---|---|---|---|---|---|---|---|"]
    for row in raw.get("runs", []):
        live = row.get("agent_tick_us_in_situ") or {}
        hot = (row.get("costs") or {}).get("agent_us_per_robot") or {}
        lines.append(f"| {row['agents']} | {num(live.get('agents'), 'd')} | "
                     f"{num(live.get('receive'), '.1f')} | {num(live.get('answer'), '.1f')} | "
                     f"{num(live.get('send'), '.1f')} | "
                     f"{num(hot.get('perception_decode'), '.1f')} | "
                     f"{num(hot.get('mind'), '.1f')} | {num(hot.get('action_encode'), '.1f')} |")
    return lines
