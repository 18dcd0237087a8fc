"""One robot's own checkpoint file: its rules, worthiness, mutation rate and rules
version, written atomically (a msgpack map, ``v`` 1) and offered to the world on rejoin.

An unreadable file is ignored with a warning (the robot joins afresh); a file that
cannot be written is a warning too: the run goes on.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import msgpack
import numpy as np

log = logging.getLogger("daedalus.agent")


def read(path: Path, label: str) -> dict | None:
    """The state kept in ``path`` (rules ``(G,)``, worthiness, mutation rate, rules
    version, tick), or None if there is none or it cannot be read."""
    if not path.is_file():
        return None
    try:
        raw = msgpack.unpackb(path.read_bytes(), raw=False)
        return {"rules": np.frombuffer(raw["rules"], "<f8").copy(),
                "worthiness": float(raw["worthiness"]),
                "mutation_rate": float(raw["mutation_rate"]),
                "rules_version": int(raw["rules_version"]), "tick": int(raw["tick"])}
    except (OSError, ValueError, KeyError, TypeError, msgpack.UnpackException) as exc:
        log.warning("%s: ignoring unreadable checkpoint %s (%s)", label, path, exc)
        return None


def write(path: Path, label: str, run: str, ident: int, tick: int, st) -> None:
    """Keep robot ``ident``'s state ``st`` (a ``MindState`` of N = 1) in ``path``, atomically."""
    data = msgpack.packb({
        "v": 1, "id": ident, "run": run, "tick": tick,
        "rules": st.rules[0].astype("<f8").tobytes(), "worthiness": float(st.worthiness[0]),
        "mutation_rate": float(st.mutation_rate[0]), "rules_version": int(st.rules_version[0]),
    }, use_bin_type=True)
    tmp = path.with_suffix(".tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_bytes(data)
        os.replace(tmp, path)
    except OSError as exc:
        log.warning("%s: cannot write checkpoint %s (%s)", label, path, exc)
