"""``daedalus run``: the main job. A world with its router on loopback, one OS process
per robot, the online corridor by default, live progress, a run directory with the
record and a summary."""

from __future__ import annotations

import asyncio
import json
import os
import sys
import time
from dataclasses import replace

from daedalus import run_registry
from daedalus.cli.common import positive_int, print_json, security_words
from daedalus.cli.security_opts import add_world_security, secure_world
from daedalus.cli.worldopts import (
    add_world_options,
    check_world_args,
    learner_setup,
    log_into,
    make_run_dir,
    scenario_of,
    summary_of,
    world_options,
)


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="the main job: world + N agent processes on this machine")
    add_world_options(p, default_scenario="corridor", learner_default="receive")
    p.add_argument("--agents", type=positive_int, default=None,
                   help="agent processes = robots (default: the scenario's, 60 in the corridor)")
    p.add_argument("--no-dashboard", action="store_true", help="plain log lines instead")
    p.add_argument("--json", action="store_true", help="print the final metrics as JSON")
    add_world_security(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from agents.protocol.transport import free_port

    check_world_args(args)  # before a run directory exists
    sc = scenario_of(args, args.agents)
    learner_setup(args, sc)  # bad options fail before a run directory exists
    run_dir = make_run_dir(args, sc)
    log_into(run_dir)
    listen = f"tcp/127.0.0.1:{free_port()}"
    opts = world_options(args, sc, listen=listen, expected=sc.robots_count, run_dir=run_dir)
    listen, kw, creds, security = secure_world(args, opts.run, run_dir,
                                               range(sc.robots_count), listen)
    opts = replace(opts, listen=listen, zenoh_kwargs=kw, security=security)
    (run_dir / "config.json").write_text(json.dumps({
        "scenario": sc.to_dict(), "seed": args.seed, "run": opts.run, "listen": listen,
        "agents": sc.robots_count, "deadline": opts.deadline, "rate": opts.rate,
        "security": security}, indent=2))
    entry = run_registry.register(opts.run, run_dir, listen, security)
    print(f"run {opts.run}: record and summary in {run_dir}; watch it with: daedalus observe "
          f"--run-dir {run_dir}; stop it with Ctrl-C or: daedalus command stop --run-dir "
          f"{run_dir}", file=sys.stderr, flush=True)
    try:
        summary = asyncio.run(_run(opts, args, run_dir, creds))
    finally:
        run_registry.unregister(entry)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    if args.json:
        print_json(summary)
    else:
        _print_summary(summary)
    return 0 if summary["state"] in ("ended",) else 1


async def _run(opts, args, run_dir, creds=None) -> dict:
    from daedalus.launcher import Launcher
    from world.process import World

    world = World(opts)
    show = _Progress(world, dashboard=not args.no_dashboard and sys.stderr.isatty())
    task = asyncio.ensure_future(world.run_async(progress=show.update))
    ready = asyncio.ensure_future(world.ready.wait())
    await asyncio.wait({task, ready}, return_when=asyncio.FIRST_COMPLETED)
    if task.done():
        task.result()  # the world failed to start: raise its error
    plugin = getattr(args, "learner_plugin", None)
    if plugin:  # its user named this code: the agents started here may use it
        from agents.mind_config import allow_for_children

        allow_for_children(plugin)
    la = Launcher(list(range(opts.scenario.robots_count)), opts.listen, world.run,
                  log_dir=run_dir / "agents", credentials=creds)
    await la.start()
    show.start()
    try:
        stats = await task
    finally:
        show.stop()
        if not await la.wait(10.0):
            await la.stop()
    wall = stats.finished - stats.started if stats.started else 0.0
    start = (round(stats.first_tick_at - _process_started_at(), 2)
             if stats.first_tick_at else None)
    return summary_of(run_dir, stats, {"wall_seconds": round(wall, 2),
                                       "seconds_to_first_tick": start,
                                       "first_tick_at": stats.first_tick_at or None,
                                       "agents": opts.scenario.robots_count,
                                       "security": opts.security})


def _process_started_at() -> float:
    """When this process was started (epoch s): the command's start, interpreter and
    imports included (Linux ``/proc``; elsewhere the time this module was imported)."""
    try:
        with open("/proc/self/stat") as f:
            ticks = int(f.read().rsplit(")", 1)[1].split()[19])  # field 22: starttime
        with open("/proc/uptime") as f:
            uptime = float(f.read().split()[0])  # s since boot, to 10 ms
        return time.time() - (uptime - ticks / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError):
        return _IMPORTED_AT


_IMPORTED_AT = time.time()


class _Progress:
    """Live rich progress (tick rate, live agents, % at goal) or plain log lines."""

    def __init__(self, world, dashboard: bool):
        self.world = world
        self.dashboard = dashboard
        self.live = None
        self.last = 0.0

    def start(self) -> None:
        if self.dashboard:
            from rich.live import Live

            # Itself as the renderable: every refresh draws the world as it is, also
            # before the first tick (compiling, agents joining).
            self.live = Live(self, refresh_per_second=4, transient=False)
            self.live.start()

    def stop(self) -> None:
        if self.live is not None:
            self.live.refresh()
            self.live.stop()

    def __rich__(self):
        return self._render()

    def update(self, world) -> None:
        now = time.monotonic()
        if now - self.last < (0.25 if self.dashboard else 2.0):
            return
        self.last = now
        if self.live is not None:
            self.live.refresh()
        elif not self.dashboard:
            print(self._line(), file=sys.stderr, flush=True)

    def _numbers(self):
        w = self.world
        eng = w.engine
        act = eng.active[0]
        at_goal = 100.0 * (eng.at_goal[0] & act).sum() / max(act.sum(), 1)
        stage = int(eng.stage[0][act].max()) + 1 if act.any() else eng.sc.world_stages
        return w.stats, int(w.joined.sum()), eng.N, at_goal, stage, int(act.sum())

    def _line(self) -> str:
        if self.world.compiling and not self.world.stats.ticks:
            return f"{_compiling(self.world)}; agents joining"
        s, live, n, at_goal, stage, active = self._numbers()
        return (f"tick {s.ticks:6d} | {s.tick_rate:6.1f} ticks/s | agents {live}/{n} | "
                f"stage {stage} | active {active} | at goal {at_goal:5.1f}% | "
                f"invalid {s.invalid_total}"
                + (f" | {_compiling(self.world)}" if self.world.compiling else ""))

    def _render(self):
        """The observer's dashboard, fed from this process's world (same view as observe)."""
        m = self.world.telemetry_map
        if m is not None:
            from observer.dashboard import render
            from observer.view import frame_from_telemetry, info_from_header

            if not hasattr(self, "_info"):
                self._info = info_from_header(self.world.header())
            return render(self._info, frame_from_telemetry(m), source="live")
        return self._panel()

    def _panel(self):
        from rich.panel import Panel
        from rich.table import Table

        s, live, n, at_goal, stage, active = self._numbers()
        t = Table.grid(padding=(0, 2))
        state = s.state
        if self.world.compiling:  # before the first tick, or beside the numpy medium's ticks
            state = f"{s.state}, {_compiling(self.world)}" if s.ticks else _compiling(self.world)
        t.add_row("state", state, "", "")
        t.add_row("tick", f"{s.ticks}", "tick rate", f"{s.tick_rate:.1f}/s")
        t.add_row("agents", f"{live}/{n} live", "deaths/rejoins", f"{s.deaths}/{s.rejoins}")
        t.add_row("stage", f"{stage} of {self.world.engine.sc.world_stages}",
                  "active robots", f"{active}")
        t.add_row("at goal", f"{at_goal:.1f}%", "invalid messages", f"{s.invalid_total}")
        sec = self.world.o.security
        t.add_row("security", security_words(sec), "", "")
        return Panel(t, title=f"daedalus run {self.world.run}", title_align="left",
                     border_style="cyan")


def _compiling(world) -> str:
    return (f"compiling the numba kernels (first run on this machine), "
            f"{time.monotonic() - world.compiling:.0f} s so far")


def _print_summary(s: dict) -> None:
    print(summary_text(s))


def _robots(n) -> str:
    return f"{n} robot" + ("" if n == 1 else "s")


def summary_text(s: dict) -> str:
    """The run's summary for a person: words where the JSON has ``[]`` or ``null``."""
    why = {"signal": "stopped by Ctrl-C/SIGTERM", "stop": "stopped by the operator",
           "abort": "aborted by the operator"}.get(s.get("stopped_by") or "", "")
    surv, damaged = s.get("survivors") or [], s.get("damaged_survivors") or []
    robots = s.get("agents", "?")
    if surv:
        goals = ", ".join(f"{v}" + (f" ({d} had collided)" if d else "")
                          for v, d in zip(surv, [*damaged, *[0] * len(surv)]))
        reached = f"robots that reached each goal in turn: {goals} (of {robots})"
    else:
        reached = f"no robot reached the first goal (of {robots})"
    ttg = s.get("time_to_goal")
    ttg = (f"80% of the robots were at the goal together at tick {ttg}" if ttg is not None
           else "80% of the robots were never at the goal at the same time")
    sec = s.get("security")
    lines = [f"run {s['state']}{' (' + why + ')' if why else ''} after {s['ticks']} ticks; "
             f"record and summary in {s['run_dir']}",
             f"  {reached}",
             f"  at the end: {s['reachability']:.1f}% of the robots within the goal's radius; "
             f"{ttg}",
             f"  collisions: {_robots(s['collisions'])} entered an obstacle; the swarm's "
             f"largest connected group was never smaller than {_robots(s['connectivity'])}",
             f"  agents alive at the end {s['agents_alive']}, invalid messages "
             f"{s['invalid_messages']}, {s.get('mean_ticks_per_s')} ticks/s"]
    if sec:
        lines.append(f"  security: {security_words(sec)}")
    return "\n".join(lines)
