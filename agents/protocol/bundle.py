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

from agents.protocol import keys
from agents.protocol.codec import MAX_ID, SCHEMA_VERSION, ProtocolError, _int, _str, _unpack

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


def check_host_name(name: str) -> str:
    """The host name, or ProtocolError (a key chunk: :func:`keys.check_host`)."""
    try:
        return keys.check_host(name)
    except ValueError as exc:
        raise ProtocolError(str(exc)) from None
