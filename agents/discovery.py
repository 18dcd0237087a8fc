"""Finding a world on a router: its runs (liveliness tokens) and Zenoh errors in one line."""

from __future__ import annotations

import asyncio
import time

from agents.protocol import keys


def zenoh_error(exc: Exception) -> str:
    """A Zenoh error in one line, without the Rust source location it ends with."""
    return str(exc).split("  at ", 1)[0].strip().rstrip("!") or type(exc).__name__


class NoWorld(Exception):
    """No world to join on this router: a one-line reason for the user."""


def live_runs(session, run: str | None = None, timeout: float = 1.0) -> list[str]:
    """Runs with a live world on this router, from the worlds' liveliness tokens.

    With ``run``, only that run's token is asked for: under access control an agent may
    query its own run's world and nothing wider (a denied query answers nothing)."""
    runs = set()
    for reply in session.liveliness().get(keys.any_world(run), timeout=timeout):
        if reply.ok is not None:
            name = keys.run_of(str(reply.ok.key_expr))
            if name is not None:
                runs.add(name)
    return sorted(runs)


async def find_run(session, loop, connect: str, timeout: float, stopper) -> str | None:
    """The run of the only world on this router, waiting up to ``timeout`` s for one.

    Raises NoWorld when none appears in time or several are live; None if stopped."""
    deadline = time.monotonic() + timeout
    while not stopper.done():
        runs = await loop.run_in_executor(None, live_runs, session, None, 1.0)
        if len(runs) == 1:
            return runs[0]
        if runs:
            raise NoWorld(f"several worlds on {connect} ({', '.join(map(repr, runs))}): "
                          "pick one with --run")
        if time.monotonic() >= deadline:
            raise NoWorld(f"no world on {connect} within {timeout:g} s (is it up? under "
                          "access control, pass --run)")
        await asyncio.wait({stopper}, timeout=0.5)
    return None
