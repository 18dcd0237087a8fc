"""Compile (or load) the numba kernels a world needs, ahead of its first tick.

numba compiles a kernel at its first call and caches it on disk (``cache=True``); on a
cold cache (a fresh clone, a new machine, an upgraded numba) the first tick of a world
would stall while its kernels compile. ``warm(scenario)`` runs one throwaway step of
that scenario through every path a world's tick takes (visibility, perception, the
reference integration and contacts, the fused kernel), so that the kernels are
compiled and cached before they are needed. Run as a module in a child process
(``python -m world.warm SCENARIO_JSON``), it fills the cache while the caller stays
responsive; the caller's own first calls then load the cached code.

``python -m world.warm --world SCENARIO_JSON`` warms only what a world process runs
(not the batch engine's fused step). ``python -m world.warm --all`` warms every
built-in scenario (the test suite does this once before its first test: compile time
is then never counted in a test's timeout).
"""

from __future__ import annotations

import asyncio
import json
import os
import subprocess
import sys
import time

import numpy as np

from agents import params, tick_native
from world import scenario

QUIET_LOAD_S = 3.0  # s: a child still busy this long when the cache could not be read


def kernels_cached() -> bool | None:
    """Whether numba's cache holds the world's visibility kernel for the current source
    (a stale entry does not count); None if numba's cache cannot be asked (its layout is
    numba's own: then the wait itself tells)."""
    try:
        from world.kernel import visible  # lazy: numba loads in the warm child, niced

        return bool(visible.visibility._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001  (any change of numba's internals: cannot tell)
        return None


def build_plain_tick() -> None:
    """Build the agents' compiled plain tick (``agents.tick_native``) if it is missing;
    a machine that cannot build it (no C compiler) leaves its agents on the Python
    tick, and each of them says so."""
    try:
        tick_native.load()
    except (tick_native.NativeError, OSError) as exc:
        print(f"the agents' compiled tick cannot be built here: {exc}", file=sys.stderr)


def warm(sc, seed: int = 1, fused: bool = True) -> float:
    """One throwaway step of scenario ``sc`` on every path of a world's tick; seconds.

    ``fused=False`` leaves out the batch engine's fused step, which a world process
    never calls (it integrates its agents' actions on the reference path): its compile
    is the longest, and a world waiting for its first tick need not pay for it."""
    from world.engine import BatchEngine  # lazy: numba loads in the warm child after os.nice(10)
    from world.perceive import perceive  # lazy: numba loads in the warm child after os.nice(10)

    t0 = time.perf_counter()
    rules = params.load(sc.controller_law, sc.controller_rules)
    eng = BatchEngine(sc, [seed], rules, mode="reference")
    vis = eng.visibility(0, sc.sensor_range)
    perceive(eng.pos[0], eng.vel[0], eng.goal_of_robots()[0], eng.spin[0], eng.obstacles[0],
             eng.radii[0], sensor_range=sc.sensor_range, obstacle_margin=sc.obstacle_margin,
             occlusion=sc.obstacles_occlusion, noise=sc.noise_sensor, seed=seed, tick=0,
             hit=eng.hit[0], damaged=eng.damaged[0], at_goal=eng.at_goal[0],
             stage=eng.stage[0], active=eng.active[0], visible=vis, walls=eng.walls[0],
             wall_half=eng.wall_half[0])
    eng.apply(np.zeros((1, eng.N, eng.D)), np.ones((1, eng.N), bool))
    build_plain_tick()  # the agents' compiled plain tick: they load it, built
    if not fused:
        return time.perf_counter() - t0
    try:
        BatchEngine(sc, [seed], rules, mode="kernel").step()
    except ValueError:  # a law of a user's without a compiled kernel: reference only
        pass
    return time.perf_counter() - t0


def start_warm(sc) -> subprocess.Popen:
    """Compile scenario ``sc``'s kernels in a child process (``python -m world.warm``),
    so that a world keeps answering joins and publishing its status meanwhile and
    nobody takes a compiling world for a silent one.

    A plain process in a session of its own, with no pipe to its parent: a Ctrl-C meant
    for the world does not reach it, and a world that stops leaves it to finish the
    compile (the cache is the next run's) instead of throwing it away (asyncio's own
    subprocesses are killed when their loop closes)."""
    return subprocess.Popen(
        [sys.executable, "-m", "world.warm", "--world", json.dumps(sc.to_dict())],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True)


async def await_kernels(world, proc, log, timeout: float = 3600.0) -> bool:
    """Wait for :func:`start_warm`'s child ``proc`` (None: nothing to wait for),
    publishing the world's status once a second until it ticks and saying in the log
    that it compiles. True if the kernels are in the cache; a child that fails costs
    only the compile at the first call, as without it. A world stopped meanwhile leaves
    the child to finish on its own."""
    if proc is None:
        return False
    t0 = time.monotonic()
    # (a world on a filled cache starts no child: here the cache is empty, or unreadable)
    quiet = 0.0 if kernels_cached() is False else QUIET_LOAD_S
    said = False
    try:
        while proc.poll() is None and not world._stop.is_set() \
                and time.monotonic() - t0 < timeout:
            # An empty cache says so at once; an unreadable one only if loading takes
            # longer than loading does (then it compiles).
            if time.monotonic() - t0 >= quiet and not said:
                log.warning("compiling the numba kernels (the first run of this code on "
                            "this machine); %s", "until they are ready, the world ticks on "
                            "its numpy medium" if not world.engine.compiled_medium
                            else "the run starts when they are ready")
                said = True
            if said:
                world.compiling = t0  # since when (monotonic s): the dashboards count
            if world.stats.ticks == 0:  # ticking, its ticks say that it is alive
                world._publish_status()
            await _first_of_timeout(world._stop, 1.0 if said else 0.1)
    finally:
        world.compiling = 0.0
        if proc.poll() is None and world._stop.is_set():
            log.warning("the kernels' compile goes on in the background (pid %d), so the "
                        "next run starts warm", proc.pid)
        elif proc.poll() is None:  # it took too long, or this wait was cancelled
            proc.kill()
            proc.wait(timeout=10)
    if proc.returncode is None or proc.returncode != 0:
        if proc.returncode is not None:
            log.warning("compiling the kernels ahead failed (exit %s)", proc.returncode)
        return False
    if said:
        log.warning("kernels ready in %.0f s", time.monotonic() - t0)
    return True


async def _first_of_timeout(event: asyncio.Event, timeout: float) -> None:
    try:
        await asyncio.wait_for(event.wait(), timeout=timeout)
    except asyncio.TimeoutError:
        pass


async def settle_kernels(world, log, timeout: float = 300.0) -> None:
    """At a world's end: a run that ended by itself lets its compile (``world._kernels``,
    the :func:`await_kernels` task) finish, so the next run starts warm, at most
    ``timeout`` s; a stopped one (Ctrl-C, an operator) leaves the compile to finish in
    the background."""
    k = world._kernels
    if k is None or k.done():
        return
    if not world.abort_reason:
        log.warning("the run has ended; finishing the kernels' compile for the next run "
                    "(Ctrl-C leaves it to finish in the background)")
        stopped = asyncio.ensure_future(world._stop.wait())
        try:
            await asyncio.wait({k, stopped}, timeout=timeout,
                               return_when=asyncio.FIRST_COMPLETED)
        finally:
            stopped.cancel()
    if not k.done():
        k.cancel()
        await asyncio.wait({k}, timeout=15)


def take_compiled_medium(world, log) -> None:
    """Between two ticks: switch the world's engine to the compiled visibility once the
    child has cached it (if that child failed, the numpy medium serves the whole run:
    compiling in the world would stall its tick loop for as long as the compile takes)."""
    k = world._kernels
    if world.engine.compiled_medium or k is None or not k.done():
        return
    world._kernels = None
    if not k.cancelled() and k.exception() is None and k.result():
        world.engine.compiled_medium = True
        log.info("compiled kernels in use from tick %d", world.engine.tick)


def warm_builtin(report=print) -> float:
    """Warm every built-in scenario (at a small robot count: the kernels are the same)."""
    total = 0.0
    for name in scenario.builtin_names():
        sc = scenario.load(name)
        sc = scenario.load(name, robots_count=min(sc.robots_count, 40))
        total += warm(sc)
    report(f"numba kernels ready for {len(scenario.builtin_names())} scenarios in {total:.1f} s")
    return total


def main(argv: list[str]) -> int:
    if argv == ["--all"]:
        warm_builtin()
        return 0
    fused = argv[:1] != ["--world"]
    argv = argv if fused else argv[1:]
    if not fused:  # a world's child: its agents starting up come first
        try:
            os.nice(10)
        except OSError:
            pass
    if len(argv) != 1:
        print("usage: python -m world.warm [--world] SCENARIO_JSON | --all", file=sys.stderr)
        return 2
    sc = scenario.from_dict(json.loads(argv[0]), "warm")
    print(f"numba kernels ready in {warm(sc, fused=fused):.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
