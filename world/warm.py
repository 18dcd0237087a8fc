"""Compile (or load) the numba kernels a world needs, ahead of its first tick.

numba compiles a kernel at its first call and caches it on disk (``cache=True``); on a
cold cache (a fresh clone, a new machine, an upgraded numba) the first tick of a world
would stall while its kernels compile. ``warm(scenario)`` runs one throwaway step of
that scenario through every path a world's tick takes (visibility, perception, the
reference integration and contacts, the fused kernel), so that the kernels are
compiled and cached before they are needed. Run as a module in a child process
(``python -m world.warm SCENARIO_JSON``), it fills the cache while the caller stays
responsive; the caller's own first calls then load the cached code.

``python -m world.warm --all`` warms every built-in scenario (the test suite does this
once before its first test: compile time is then never counted in a test's timeout).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np


def warm(sc, seed: int = 1) -> float:
    """One throwaway step of scenario ``sc`` on every path of a world's tick; seconds."""
    from agents import params
    from world.engine import BatchEngine
    from world.perceive import perceive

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
    try:
        BatchEngine(sc, [seed], rules, mode="kernel").step()
    except ValueError:  # a law of a user's without a compiled kernel: reference only
        pass
    return time.perf_counter() - t0


def start_warm(sc):
    """Compile scenario ``sc``'s kernels in a child process (``python -m world.warm``),
    so that a world keeps answering joins and publishing its status meanwhile and
    nobody takes a compiling world for a silent one. A future of the process."""
    import asyncio

    return asyncio.ensure_future(asyncio.create_subprocess_exec(
        sys.executable, "-m", "world.warm", json.dumps(sc.to_dict()),
        stdin=asyncio.subprocess.DEVNULL, stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.PIPE))


async def await_kernels(world, warming, log, timeout: float = 3600.0) -> None:
    """Wait for :func:`start_warm`'s child (None: nothing to wait for), publishing the
    world's status once a second and saying in the log that it compiles. A child that
    fails costs only the compile at the first tick, as without it."""
    import asyncio

    if warming is None:
        return
    t0 = time.monotonic()
    proc = await warming
    waiter = asyncio.ensure_future(proc.communicate())
    said = False
    try:
        while not waiter.done() and not world._stop.is_set() \
                and time.monotonic() - t0 < timeout:
            await asyncio.wait({waiter}, timeout=1.0)
            if not waiter.done():
                if not said:
                    log.warning("compiling the numba kernels (the first run of this code on "
                                "this machine); the run starts when they are ready")
                    said = True
                world.compiling = True
                world._publish_status()
    finally:
        world.compiling = False
        if not waiter.done():
            try:
                proc.kill()
            except ProcessLookupError:  # it ended meanwhile: only its pipes are left
                pass
            await asyncio.wait({waiter}, timeout=10)
    if waiter.done() and not waiter.cancelled():
        _out, err = waiter.result()
        if proc.returncode != 0:
            log.warning("compiling the kernels ahead failed (%s); they compile at the first "
                        "tick", (err or b"").decode(errors="replace").strip()[-300:])
        elif said:
            log.warning("kernels ready in %.0f s", time.monotonic() - t0)


def warm_builtin(report=print) -> float:
    """Warm every built-in scenario (at a small robot count: the kernels are the same)."""
    from world import scenario

    total = 0.0
    for name in scenario.builtin_names():
        sc = scenario.load(name)
        sc = scenario.load(name, robots_count=min(sc.robots_count, 40))
        total += warm(sc)
    report(f"numba kernels ready for {len(scenario.builtin_names())} scenarios in {total:.1f} s")
    return total


def main(argv: list[str]) -> int:
    from world import scenario

    if argv == ["--all"]:
        warm_builtin()
        return 0
    if len(argv) != 1:
        print("usage: python -m world.warm SCENARIO_JSON | --all", file=sys.stderr)
        return 2
    sc = scenario.from_dict(json.loads(argv[0]), "warm")
    print(f"numba kernels ready in {warm(sc):.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
