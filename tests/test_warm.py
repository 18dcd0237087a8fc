"""world.warm: the kernels compiled ahead, and a world stopped while they compile."""

from __future__ import annotations

import asyncio
import logging
import sys
from types import SimpleNamespace

from world import scenario
from world.warm import await_kernels, warm


def test_warm_runs_every_path_of_a_tick():
    assert warm(scenario.load("rooms", robots_count=6)) >= 0.0


def test_a_world_stopped_while_its_compiler_child_has_just_ended_stops_cleanly():
    async def run():
        child = asyncio.ensure_future(asyncio.create_subprocess_exec(
            sys.executable, "-c", "pass", stdout=asyncio.subprocess.PIPE,
            stderr=asyncio.subprocess.PIPE))
        proc = await child
        await asyncio.wait_for(proc.wait(), timeout=30)  # ended; its pipes not read yet
        world = SimpleNamespace(_stop=asyncio.Event(), compiling=0.0,
                                stats=SimpleNamespace(ticks=0),
                                engine=SimpleNamespace(compiled_medium=True),
                                _publish_status=lambda: None)
        world._stop.set()
        await await_kernels(world, child, logging.getLogger("test"))
        return world

    assert asyncio.run(run()).compiling == 0.0
