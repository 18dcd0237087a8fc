"""world.warm: the kernels compiled ahead, and a world stopped while they compile."""

from __future__ import annotations

import asyncio
import logging
import subprocess
import sys
from types import SimpleNamespace

from world import scenario
from world.warm import await_kernels, warm


def test_warm_runs_every_path_of_a_tick():
    assert warm(scenario.load("rooms", robots_count=6)) >= 0.0


def _world(stopped: bool):
    world = SimpleNamespace(_stop=asyncio.Event(), compiling=0.0,
                            stats=SimpleNamespace(ticks=0),
                            engine=SimpleNamespace(compiled_medium=True),
                            _publish_status=lambda: None)
    if stopped:
        world._stop.set()
    return world


def test_a_world_stopped_while_its_compiler_child_has_just_ended_stops_cleanly():
    async def run():
        child = subprocess.Popen([sys.executable, "-c", "pass"])
        child.wait(timeout=30)  # ended before the world looked
        world = _world(stopped=True)
        ok = await await_kernels(world, child, logging.getLogger("test"))
        return world, ok

    world, ok = asyncio.run(run())
    assert world.compiling == 0.0 and ok is True


def test_a_world_stopped_mid_compile_leaves_the_compile_to_finish(caplog):
    """Ctrl-C during the first compile: the child goes on (its own session, no pipe to
    the world), so the next run starts on a filled cache instead of compiling again."""
    # a child that compiles until told to stop: it ends when its stdin closes
    child = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"],
                             stdin=subprocess.PIPE, start_new_session=True)
    try:
        with caplog.at_level(logging.WARNING):
            ok = asyncio.run(await_kernels(_world(stopped=True), child,
                                           logging.getLogger("test")))
        assert ok is False and child.poll() is None, "the compile was thrown away"
        assert "goes on in the background" in caplog.text
        child.stdin.close()  # the compile finishes on its own
        assert child.wait(timeout=30) == 0
    finally:
        if child.poll() is None:
            child.kill()
