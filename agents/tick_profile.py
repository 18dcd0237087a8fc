"""Where one agent's tick spends its CPU in a live run (opt-in, for benchmarks).

With ``DAEDALUS_TICK_PROFILE=DIR`` in its environment, an agent whose tick runs on the
Zenoh callback thread measures the thread CPU time of each perception's three parts:
``receive`` (the payload out of Zenoh), ``answer`` (validate, the controller, the body's
bookkeeping) and ``send`` (encode and put), and writes their means in microseconds to
``DIR/agent-K.json`` when it stops. ``daedalus bench distributed`` sets it for its full
runs and sets these beside the same pieces timed hot in one process
(``daedalus.bench.costs``): many processes sharing two cores run every piece with cold
caches.
"""

from __future__ import annotations

import json
import logging
import os
import statistics
import time
from pathlib import Path

PROFILE_ENV = "DAEDALUS_TICK_PROFILE"
log = logging.getLogger("daedalus.agent")
PARTS = ("receive", "answer", "send")


class TickProfile:
    """Thread CPU nanoseconds of each part, summed over ``ticks`` perceptions."""

    def __init__(self, folder: Path, agent_id: int) -> None:
        self.path = folder / f"agent-{agent_id}.json"
        self.ns = dict.fromkeys(PARTS, 0)
        self.ticks = 0

    @classmethod
    def from_env(cls, agent_id: int) -> TickProfile | None:
        folder = os.environ.get(PROFILE_ENV)
        return cls(Path(folder), agent_id) if folder else None

    def callback(self, gate, answer, send):
        """A subscriber callback that, inside ``gate`` (the tick against the agent's
        undeclaring, ``agents.lifecycle.TickGate``), runs ``answer(bytes) -> action |
        None`` then ``send(action)``, timing each part on this thread's CPU clock."""
        clock, ns = time.thread_time_ns, self.ns

        def on_sample(sample) -> None:
            with gate as open_:
                if not open_:
                    return
                t0 = clock()
                data = sample.payload.to_bytes()
                t1 = clock()
                out = answer(data)
                t2 = clock()
                if out is not None:
                    send(out)
                t3 = clock()
            ns["receive"] += t1 - t0
            ns["answer"] += t2 - t1
            ns["send"] += t3 - t2
            self.ticks += 1

        return on_sample

    def write(self) -> None:
        """The means per perception, microseconds (nothing if no perception came)."""
        if not self.ticks:
            return
        us = {k: v / self.ticks / 1e3 for k, v in self.ns.items()}
        try:
            self.path.write_text(json.dumps({"ticks": self.ticks, "us": us}))
        except OSError as exc:  # the benchmark's folder gone: say so, the agent goes on
            log.warning("tick profile not written to %s: %s", self.path,
                        exc.strerror or exc)


def read_profiles(folder: Path) -> dict | None:
    """The median over agents of each part's mean (us), and how many agents reported."""
    rows = []
    for f in sorted(folder.glob("agent-*.json")):
        try:
            rows.append(json.loads(f.read_text())["us"])
        except (OSError, ValueError, KeyError):
            continue
    if not rows:
        return None
    return {"agents": len(rows),
            **{k: statistics.median(r[k] for r in rows) for k in PARTS}}
