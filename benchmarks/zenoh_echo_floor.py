"""The thinnest possible lockstep over Zenoh: how fast can N agent processes answer at all?

A thin entry point to :mod:`daedalus.bench.echo_floor` (which ``daedalus bench
distributed`` also runs, beside the full and the bare world)::

    python benchmarks/zenoh_echo_floor.py --agents 100 --ticks 1000 --mode asyncio

Prints ticks/s. ``--mode asyncio``: the agent's subscriber callback hands the payload
to asyncio, which puts the reply (the shape of ``daedalus agent``); ``--mode
callback``: the reply is put from inside the callback.
"""

from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from daedalus.bench.echo_floor import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(prog="zenoh_echo_floor.py"))
