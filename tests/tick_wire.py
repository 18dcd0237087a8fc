"""Take a binary tick record apart and put it back with one field changed (tests only).

The tick records (``agents.protocol.tick``) have no field names on the wire, so the
malformed messages the decoders must refuse are built here: ``parts`` gives a record's
header values and body blocks by name, ``join`` packs them again; a header value given
to ``join`` is written as is (a wrong count or length included), anything not given is
taken from the parts, lengths and counts computed from the blocks.
"""

from __future__ import annotations

import struct

import msgpack

from agents.protocol.tick import ACTION, PERCEPTION

P_HEADER = ("magic", "version", "dim", "flags", "paused", "stage", "run_len", "k", "l",
            "tick", "id", "n", "inbox_len")
A_HEADER = ("magic", "version", "dim", "stuck", "run_len", "tick", "id", "w", "mu", "rv",
            "outbox_len")


def parts(data: bytes) -> dict:
    """Header values and blocks (``run`` bytes, ``floats``/``rid``/``rspin``/``cmd`` lists,
    ``tail`` bytes: the inbox or outbox) of a valid perception or action record."""
    if data[:2] == b"DP":
        h = dict(zip(P_HEADER, PERCEPTION.unpack_from(data)))
        o = PERCEPTION.size + h["run_len"]
        d, k, m = h["dim"], h["k"], h["l"]
        nf = d * (2 + k + m) + m
        h["run"] = data[PERCEPTION.size:o]
        h["floats"] = list(struct.unpack_from(f"<{nf}d", data, o))
        h["rid"] = list(struct.unpack_from(f"<{k}i", data, o + 8 * nf))
        h["rspin"] = list(struct.unpack_from(f"<{k}b", data, o + 8 * nf + 4 * k))
        h["tail"] = data[o + 8 * nf + 5 * k:]
        return h
    h = dict(zip(A_HEADER, ACTION.unpack_from(data)))
    o = ACTION.size + h["run_len"]
    h["run"] = data[ACTION.size:o]
    h["cmd"] = list(struct.unpack_from(f"<{h['dim']}d", data, o))
    h["tail"] = data[o + 8 * h["dim"]:]
    return h


def join(p: dict, **raw) -> bytes:
    """The record of parts ``p`` with ``raw`` header values or blocks replacing theirs."""
    p = {**p, **raw}
    tail = p["tail"] if isinstance(p["tail"], bytes) else msgpack.packb(p["tail"])
    if "floats" in p:
        k = raw.get("k", len(p["rid"]))
        values = [p[f] for f in P_HEADER]
        values[P_HEADER.index("k")] = k
        for name, value in (("run_len", len(p["run"])), ("inbox_len", len(tail))):
            values[P_HEADER.index(name)] = raw.get(name, value)
        body = (struct.pack(f"<{len(p['floats'])}d", *p["floats"])
                + struct.pack(f"<{len(p['rid'])}i", *p["rid"])
                + struct.pack(f"<{len(p['rspin'])}b", *p["rspin"]))
        return PERCEPTION.pack(*values) + p["run"] + body + tail
    values = [p[f] for f in A_HEADER]
    for name, value in (("run_len", len(p["run"])), ("outbox_len", len(tail))):
        values[A_HEADER.index(name)] = raw.get(name, value)
    body = struct.pack(f"<{len(p['cmd'])}d", *p["cmd"])
    return ACTION.pack(*values) + p["run"] + body + tail
