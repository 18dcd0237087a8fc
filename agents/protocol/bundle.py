"""One message per host per tick: the tick traffic of K robots run by one process.

A host (``daedalus agent --ids``, ``daedalus launch --per-process K``) runs several
robots in one OS process. The world still filters every robot's perception (range,
occlusion, radio) and encodes it exactly as for a robot of its own process; a bundle only
carries those per-robot messages side by side, so each item is validated by the
per-robot codec (:func:`agents.protocol.tick.read_perception`, ``ActionMsg.decode``) and
a robot cannot tell which host runs it. ``items`` is a list of msgpack ``bin`` and
``ids`` the robot of each (ascending); the envelope is validated here (run, tick, host,
ids), each item by its receiver, which also checks the item names the same robot.
"""

from __future__ import annotations

import msgpack
import numpy as np

from agents.protocol.codec import (
    MAX_ID,
    MAX_OUTBOX,
    SCHEMA_VERSION,
    ProtocolError,
    _arr,
    _int,
    _pack_radio,
    _radio_list,
    _str,
    _unpack,
)
from agents.protocol.tick import ActionMsg

KINDS = ("perceptions", "actions")
MAX_ROBOTS = 4096  # robots of one host


def encode_bundle(kind: str, run: str, tick: int, host: str, items: list[bytes],
                  ids: list[int]) -> bytes:
    """A bundle of per-robot messages ``items`` (each already encoded) of robots ``ids``."""
    if kind not in KINDS:
        raise ValueError(f"bundle kind {kind!r}")
    return msgpack.packb({"v": SCHEMA_VERSION, "t": kind, "run": run, "tick": tick,
                          "host": host, "ids": ids, "items": items}, use_bin_type=True)


def decode_bundle(data: bytes, kind: str, run: str,
                  host: str) -> tuple[int, list[bytes], list[int]]:
    """``(tick, items, ids)`` of a bundle for ``run`` and ``host``; ProtocolError if the
    envelope is malformed (the items are still to be validated one by one)."""
    m = _unpack(data, kind)
    if _str(m, "run") != run:
        raise ProtocolError("wrong run")
    if _str(m, "host") != host:
        raise ProtocolError("wrong host")
    tick = _int(m, "tick")
    items = m.get("items")
    if not isinstance(items, list) or len(items) > MAX_ROBOTS:
        raise ProtocolError("bad items")
    if not all(isinstance(x, bytes) for x in items):
        raise ProtocolError("bad item")
    ids = m.get("ids")
    if (not isinstance(ids, list) or len(ids) != len(items)
            or not all(type(k) is int and 0 <= k <= MAX_ID for k in ids)
            or any(a >= b for a, b in zip(ids, ids[1:]))):
        raise ProtocolError("bad ids")
    return tick, items, ids


# ------------------------------------------------------------------ columnar actions
# A host's actions travel as columns: the world validates them with a few array
# operations instead of one msgpack map per robot (measured: the per-robot decode was
# the largest piece of the world's serial part at 1,000 robots, docs/distributed.md).
def encode_actions(run: str, tick: int, host: str, actions: list) -> bytes:
    """``actions``: ``ActionMsg`` of the host's robots (ascending ids, one tick) as one
    columnar bundle: ids int32, cmd float64 (K, D), w and mu float64, rv int64, stuck
    uint8, and the outboxes of the robots that have one as ``[[id, [radio...]], ...]``."""
    ids = [a.id for a in actions]
    cmd = np.array([a.command for a in actions], "<f8").reshape(len(actions), -1)
    return msgpack.packb({
        "v": SCHEMA_VERSION, "t": "actions", "run": run, "tick": tick, "host": host,
        "ids": np.asarray(ids, "<i4").tobytes(), "cmd": cmd.tobytes(),
        "w": np.asarray([a.worthiness for a in actions], "<f8").tobytes(),
        "mu": np.asarray([a.mutation_rate for a in actions], "<f8").tobytes(),
        "rv": np.asarray([a.rules_version for a in actions], "<i8").tobytes(),
        "stuck": np.asarray([a.stuck for a in actions], "u1").tobytes(),
        "outbox": [[a.id, _pack_radio(a.outbox)] for a in actions if a.outbox],
    }, use_bin_type=True)


def decode_actions(data: bytes, run: str, host: str, n_robots: int, dim: int,
                   vmax: float) -> tuple[list, list[tuple[int, str]]]:
    """``(actions, refused)`` of a columnar bundle: ``ActionMsg`` per valid row, and
    ``(id, reason)`` per row refused by the per-robot rules of ``ActionMsg.decode``
    (finite command within vmax, worthiness, mutation rate, rules version, outbox).
    ProtocolError if the envelope is malformed (the whole bundle is then dropped)."""
    m = _unpack(data, "actions")
    if _str(m, "run") != run:
        raise ProtocolError("wrong run")
    if _str(m, "host") != host:
        raise ProtocolError("wrong host")
    tick = _int(m, "tick")
    ids = _arr(m, "ids", "<i4", max_count=MAX_ROBOTS)
    k = ids.size
    if k and (ids[0] < 0 or ids[-1] >= n_robots or (k > 1 and (np.diff(ids) <= 0).any())):
        raise ProtocolError("bad ids")
    cmd = _arr(m, "cmd", "<f8", k * dim, finite=False).reshape(k, dim)
    w = _arr(m, "w", "<f8", k, finite=False)
    mu = _arr(m, "mu", "<f8", k, finite=False)
    rv = _arr(m, "rv", "<i8", k)
    stuck = _arr(m, "stuck", "u1", k)
    boxes = m.get("outbox")
    if not isinstance(boxes, list) or len(boxes) > k:
        raise ProtocolError("bad outbox")
    r2 = cmd[:, 0] * cmd[:, 0]
    for d in range(1, dim):
        r2 = r2 + cmd[:, d] * cmd[:, d]
    bad = {}
    for why, mask in (("command above vmax", ~(np.sqrt(r2) <= vmax * (1.0 + 1e-6))),
                      ("non-finite cmd", ~np.isfinite(cmd).all(axis=1)),
                      ("bad w", ~((w >= -1e9) & (w <= 1e9))),
                      ("bad mu", ~((mu >= 0.0) & (mu <= 1.0))),
                      ("bad rv", (rv < 0) | (rv > 2**40)), ("bad stuck", stuck > 1)):
        for i in np.nonzero(mask)[0].tolist():
            bad.setdefault(i, why)
    row = {int(x): i for i, x in enumerate(ids.tolist())}
    outboxes: dict[int, list] = {}
    for entry in boxes:
        if (not isinstance(entry, list) or len(entry) != 2 or type(entry[0]) is not int
                or entry[0] not in row or entry[0] in outboxes):
            raise ProtocolError("bad outbox entry")
        try:
            outboxes[entry[0]] = _radio_list({"o": entry[1]}, "o", n_robots, sent=True,
                                             limit=MAX_OUTBOX)
        except ProtocolError as exc:
            bad.setdefault(row[entry[0]], f"outbox: {exc}")
    ids_l, cmd_l = ids.tolist(), cmd.tolist()
    w_l, mu_l, rv_l, st_l = w.tolist(), mu.tolist(), rv.tolist(), stuck.tolist()
    actions = [ActionMsg(run, tick, ids_l[i], cmd_l[i], outbox=outboxes.get(ids_l[i], []),
                         worthiness=w_l[i], mutation_rate=mu_l[i], rules_version=rv_l[i],
                         stuck=bool(st_l[i]))
               for i in range(k) if i not in bad]
    return actions, [(ids_l[i], why) for i, why in sorted(bad.items())]
