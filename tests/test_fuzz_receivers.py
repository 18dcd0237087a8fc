"""Every receiver-side decoder against 10,000 malformed messages (fixed seed).

Each message is built to be invalid by construction: random bytes, strict prefixes of
valid messages (a msgpack map's prefix is always incomplete), valid maps with one field
of a wrong type, huge arrays and strings, NaN and infinities, ids and enumerations out
of range, wrong schema versions and type tags, deep nesting. Every one must raise
:class:`ProtocolError` and nothing else, quickly; the count of rejections must equal
the count sent. (Hypothesis explores the same space in tests/test_protocol.py; this
file pins a reproducible corpus and counts.)
"""

from __future__ import annotations

import math
import time
from collections import Counter

import msgpack
import numpy as np
import pytest

from agents.perception import Perception
from agents.protocol.bundle import (
    decode_actions,
    decode_perceptions_columnar,
    encode_actions,
    encode_perceptions_columnar,
)
from agents.protocol.messages import (
    MAX_ID,
    MAX_INBOX,
    MAX_MESSAGE,
    MAX_NEIGHBOURS,
    MAX_OUTBOX,
    RADIO_KINDS,
    ActionMsg,
    CommandMsg,
    JoinReply,
    JoinRequest,
    PerceptionMsg,
    PoseMsg,
    ProtocolError,
    StatusMsg,
    check_radio,
    decode_map,
    encode_map,
    f8,
)
from tests import tick_wire

SEED = 20261214


def _all_rows(result):
    """A columnar bundle refuses bad rows one by one: here, one refused row is a refusal."""
    actions, refused = result
    if refused:
        raise ProtocolError(refused[0][1])
    return actions
TOTAL = 10_000
RUN, N, DIM, VMAX, ME = "r", 10, 2, 1.0, 3

# ------------------------------------------------------------------ valid originals
def _batch() -> Perception:
    """A batch perception of N robots: robot 2 sees robots 1 and 4 and one obstacle,
    robot ME sees robot 0 and two obstacles."""
    p = Perception(velocity=np.full((N, DIM), 0.1), goal=np.full((N, DIM), 5.0),
                   robot_rel=np.zeros((N, 2, DIM)), robot_id=np.full((N, 2), -1),
                   robot_spin=np.zeros((N, 2), np.int8), obstacle_rel=np.zeros((N, 2, DIM)),
                   obstacle_radius=np.zeros((N, 2)), hit=np.zeros(N, bool),
                   damaged=np.zeros(N, bool), at_goal=np.zeros(N, bool),
                   stage=np.zeros(N, np.int64), active=np.ones(N, bool))
    p.robot_id[2], p.robot_rel[2] = [1, 4], [[1.0, 1.0], [2.0, -2.0]]
    p.robot_id[ME, 0], p.robot_rel[ME, 0] = 0, [3.0, 0.5]
    p.obstacle_radius[2, 0], p.obstacle_rel[2, 0] = 0.5, [3.0, 3.0]
    p.obstacle_radius[ME], p.obstacle_rel[ME] = [0.5, 1.5], [[1.0, 1.0], [-2.0, 0.0]]
    return p



_BEACON = {"k": "beacon", "to": -1, "from": 1, "w": 12.5, "mu": 0.05, "mv": True, "rv": 2}
_RULES = {"k": "rules", "to": ME, "from": 4, "what": "rr", "g": f8(np.linspace(0, 1, 13)),
          "mu": 0.03, "w": 40.0, "rv": 7}


def _originals() -> dict[str, bytes]:
    state = {"rules": np.linspace(0.1, 1.0, 10), "worthiness": 900.0, "mutation_rate": 0.05,
             "rules_version": 3, "tick": 40}
    return {
        "perception": PerceptionMsg(
            RUN, 5, ME, N, np.array([0.1, 0.2]), np.array([10.0, -3.0]), np.array([1, 4]),
            np.array([[1.0, 1.0], [2.0, -2.0]]), np.array([0, 1]), np.array([[3.0, 3.0]]),
            np.array([0.5]), 9, 0, paused=False,
            inbox=[_BEACON, {**_RULES, "g": np.frombuffer(_RULES["g"])}]).encode(),
        "action": ActionMsg(RUN, 5, ME, np.array([0.3, -0.4]), outbox=[
            {"k": "beacon", "to": -1, "w": 1.0, "mu": 0.1, "mv": False, "rv": 1},
            {"k": "req", "to": 2, "what": "all"}], worthiness=800.0, mutation_rate=0.01,
            rules_version=4, stuck=True).encode(),
        "pose": PoseMsg(RUN, 5, ME, np.array([1.0, 2.0]), np.array([0.0, 0.1])).encode(),
        "join": JoinRequest(RUN, ME, "sim", 4242, state=state).encode(),
        "welcome": JoinReply(True, RUN, ME, seed=99, tick=3, n_robots=N, dim=DIM,
                             mind={"law": 0, "vmax": 1.0}, rules=np.linspace(0, 1, 10), spin=1,
                             worthiness=1000.0, mutation_rate=0.05, rules_version=2,
                             silence_timeout=3.0, world=77).encode(),
        "status": StatusMsg(RUN, "running", 17, world=77, checkpoint=12).encode(),
        "command": CommandMsg(RUN, "pause", "alice", "lunch").encode(),
        "map": encode_map("telemetry", {"tick": 3, "rate": 20.5, "pos": f8(np.zeros(4))}),
        "bundle": encode_perceptions_columnar(RUN, 5, "h0-9", N, _batch(), np.full(N, 9),
                                              [2, ME], {ME: [_BEACON]}),
        "actions": encode_actions(RUN, 5, "h0-9", [ActionMsg(RUN, 5, ME, [0.1, 0.2])]),
    }


# decoder name -> (original key, decode function)
DECODERS = {
    "PerceptionMsg": ("perception", lambda d: PerceptionMsg.decode(d, RUN, ME)),
    "ActionMsg": ("action", lambda d: ActionMsg.decode(d, RUN, N, DIM, VMAX)),
    "PoseMsg": ("pose", lambda d: PoseMsg.decode(d, RUN, N, DIM)),
    "JoinRequest": ("join", JoinRequest.decode),
    "JoinReply": ("welcome", JoinReply.decode),
    "StatusMsg": ("status", StatusMsg.decode),
    "CommandMsg": ("command", CommandMsg.decode),
    "decode_map": ("map", lambda d: decode_map(d, "telemetry")),
    "decode_perceptions_columnar": ("bundle", lambda d: decode_perceptions_columnar(
        d, RUN, "h0-9")),
    "decode_actions": ("actions", lambda d: _all_rows(decode_actions(d, RUN, "h0-9", N, DIM,
                                                                     VMAX))),
    "check_radio": (None, lambda item: check_radio(item, N, sent=False)),
}

# The tick records are binary (``agents.protocol.tick``): no field has a type on the
# wire, so their "wrong type" is a header value out of its range or a length that does
# not match the body, and a radio tail that is not a list.
BINARY = ("perception", "action")
BINARY_WRONG = {
    "perception": [("dim", 1), ("dim", 4), ("paused", 2), ("flags", 200), ("stage", 1001),
                   ("tick", -5), ("k", 3), ("k", 1), ("l", 2), ("run_len", 2),
                   ("run_len", 300), ("inbox_len", 3), ("tail", {"k": "beacon"}),
                   ("tail", 3), ("tail", [None]), ("tail", [1, 2]), ("tail", b"\xc1")],
    "action": [("dim", 3), ("dim", 1), ("stuck", 2), ("tick", -1), ("rv", 2**41),
               ("w", 2e9), ("mu", -0.1), ("run_len", 0), ("outbox_len", 1),
               ("tail", "x"), ("tail", [None]), ("tail", {"k": "req"}), ("tail", b"\xc1")],
}
# Every field each msgpack decoder checks, by kind (the wrong values below are wrong for it).
FIELDS = {
    "pose": {"run": "str", "tick": "int", "id": "int", "pos": "bin", "vel": "bin"},
    "join": {"run": "str", "id": "int", "body": "choice", "pid": "int", "state": "state"},
    "welcome": {"run": "str", "id": "int", "seed": "int", "tick": "int", "n": "int",
                "dim": "int", "mind": "dict", "rules": "bin", "spin": "int", "w": "num",
                "mu": "num", "rv": "int", "silence": "num", "inc": "int"},
    "status": {"run": "str", "state": "choice", "tick": "int", "inc": "int", "ckpt": "int"},
    "command": {"run": "str", "verb": "choice", "operator": "str", "reason": "str"},
    "bundle": {"run": "str", "tick": "int", "host": "choice", "n": "int", "paused": "bool",
               "ids": "bin", "vel": "bin", "goal": "bin", "rc": "bin", "rid": "bin",
               "rrel": "bin", "rspin": "bin", "oc": "bin", "orel": "bin", "orad": "bin",
               "flags": "bin", "stage": "bin", "inbox": "list"},
    "actions": {"run": "str", "tick": "int", "host": "choice", "ids": "bin", "cmd": "bin",
                "w": "bin", "mu": "bin", "rv": "bin", "stuck": "bin", "outbox": "list"},
}
FLOAT_FIELDS = {"pose": ["pos", "vel"],
                "welcome": ["rules", "w", "mu", "silence"], "join": ["state"],
                "bundle": ["vel", "goal", "rrel", "orel", "orad"]}
WRONG = {
    "int": ["7", 1.5, [1], {"a": 1}, None, True, False, b"\x01", -1, 2**63, float("nan")],
    "num": ["7", [1.0], {"a": 1.0}, None, True, b"", float("nan"), float("inf"),
            -float("inf"), 1e300],
    "str": [7, 1.5, None, True, [], {"s": "t"}, b"run"],
    "choice": [7, None, True, b"sim", "bogus", "", "RUNNING"],
    "bool": [0, 1, "true", None, 1.0, [], b"\x01"],
    "bin": ["abc", 3, None, [1.0, 2.0], True, {"b": b""}, 2.5],
    "list": ["x", 3, None, {"k": "beacon"}, True, b"[]", [1, 2], [None]],
    "dict": ["x", 3, None, [1], True, b"{}", 0.0],
    "state": ["x", 3, [1], True, b"{}", {}, {"rules": "x"}],
}


def _pack(m) -> bytes:
    return msgpack.packb(m, use_bin_type=True)


def _pack_raw(m: dict, field: str, raw: bytes) -> bytes:
    """``m`` packed with ``field``'s value replaced by the msgpack bytes ``raw``."""
    p = msgpack.Packer(use_bin_type=True)
    out = [p.pack_map_header(len(m))]
    for k, v in m.items():
        out.append(p.pack(k))
        out.append(raw if k == field else p.pack(v))
    return b"".join(out)


def _nested(depth: int) -> bytes:
    return b"\x91" * depth + b"\xc0"  # [[[...[nil]...]]]


class Corpus:
    """Malformed messages for every decoder, from one seeded generator."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)
        self.orig = _originals()
        self.maps = {k: (tick_wire.parts(v) if k in BINARY else msgpack.unpackb(v, raw=False))
                     for k, v in self.orig.items()}

    def pick(self, seq):
        return seq[int(self.rng.integers(len(seq)))]

    def radio(self) -> dict:
        return dict(self.pick([_BEACON, _RULES, {"k": "req", "to": 2, "from": 0, "what": "gr"},
                               {"k": "warn", "to": -1, "from": 9, "mu": 0.5},
                               {"k": "credit", "to": 5, "from": 6, "amt": 3.0, "rv": 1}]))

    # --- categories: each returns a malformed input for ``name`` or None (not applicable)
    def random_bytes(self, name, key):
        n = int(self.rng.integers(0, 300))
        return self.rng.integers(0, 256, n, dtype=np.uint8).tobytes()  # (radio: not a map)

    def truncated(self, name, key):
        if name == "check_radio":  # a radio map with one required field missing
            item = self.radio()
            del item[self.pick(sorted(item))]
            return item
        data = self.orig[key]
        return data[: int(self.rng.integers(0, len(data)))]

    def wrong_type(self, name, key):
        if name == "check_radio":
            item = self.radio()
            spec = RADIO_KINDS[item["k"]]
            field = self.pick(sorted(set(item) - {"k"}))
            rule = spec.get(field, (int,))
            kind = {float: "num", int: "int", bool: "bool", str: "choice", bytes: "bin"}[rule[0]]
            wrong = [v for v in WRONG[kind] if not (field == "to" and v == -1)]  # -1: broadcast
            item[field] = self.pick(wrong)
            return item
        if name == "decode_map":  # it checks only the version and the tag
            m = dict(self.maps[key])
            m[self.pick(["v", "t"])] = self.pick([None, "1", [1], {"v": 1}, b"telemetry", 2])
            return _pack(m)
        if key in BINARY:
            field, value = self.pick(BINARY_WRONG[key])
            return tick_wire.join(self.maps[key], **{field: value})
        m = dict(self.maps[key])
        field = self.pick(sorted(FIELDS[key]))
        m[field] = self.pick(WRONG[FIELDS[key][field]])
        return _pack(m)

    def huge(self, name, key):
        r = int(self.rng.integers(4))
        if name == "check_radio":
            item = dict(_RULES)
            item["g"] = f8(np.zeros(int(self.rng.integers(14, 20000))))
            return item
        if key in BINARY:
            return self.huge_record(key, r)
        m = dict(self.maps[key])
        if r == 0:  # more elements than any msgpack array may hold here
            m[self.pick(sorted(m))] = list(range(9000))
            return _pack(m)
        if r == 1:  # a string longer than any field may be
            m[self.pick(sorted(m))] = "x" * int(self.rng.integers(257, 20000))
            return _pack(m)
        if r == 2 and self.rng.random() < 0.02:  # over the message size limit (rarely: 4 MB)
            return self.orig[key] + b"\x00" * (MAX_MESSAGE + 1 - len(self.orig[key]))
        big = {"perception": ("rid", np.arange(MAX_NEIGHBOURS + 1, dtype="<i4").tobytes()),
               "action": ("outbox", [{"k": "req", "to": 1, "what": "or"}] * (MAX_OUTBOX + 1)),
               "pose": ("pos", f8(np.zeros(50_000))), "join": ("state", {
                   **self.maps["join"]["state"], "rules": f8(np.zeros(5000))}),
               "welcome": ("rules", f8(np.zeros(5000))), "status": ("tick", 2**64 - 1),
               "command": ("reason", "y" * 300), "map": ("v", 2**64 - 1),
               "bundle": ("ids", np.arange(5000, dtype="<i4").tobytes()),
               "actions": ("ids", np.arange(5000, dtype="<i4").tobytes())}[key]
        if key == "perception" and self.rng.random() < 0.5:
            big = ("inbox", [dict(_BEACON)] * (MAX_INBOX + 1))
        m[big[0]] = big[1]
        return _pack(m)

    def huge_record(self, key, r):
        p = self.maps[key]
        if r == 2 and self.rng.random() < 0.02:  # over the message size limit (rarely: 4 MB)
            return tick_wire.join(p, tail=b"\x00" * (MAX_MESSAGE + 1))
        if key == "action":
            return tick_wire.join(p, tail=[{"k": "req", "to": 1, "what": "or"}] * (MAX_OUTBOX + 1))
        if r == 0:  # a count no message may hold, its body included
            k = MAX_NEIGHBOURS + 1
            return tick_wire.join(p, rid=list(range(k)), rspin=[0] * k,
                                  floats=p["floats"][:4] + [0.0] * (2 * k) + p["floats"][8:])
        if r == 1:  # a run name longer than any may be
            return tick_wire.join(p, run=b"x" * int(self.rng.integers(257, 2000)))
        return tick_wire.join(p, tail=[dict(_BEACON)] * (MAX_INBOX + 1))

    def non_finite(self, name, key):
        bad = self.pick([math.nan, math.inf, -math.inf])
        if name == "check_radio":
            item = self.pick([dict(_BEACON), dict(_RULES)])
            field = self.pick(["w", "mu", "g"] if item["k"] == "rules" else ["w", "mu"])
            if field == "g":
                g = np.linspace(0, 1, 13)
                g[int(self.rng.integers(13))] = bad
                item["g"] = f8(g)
            else:
                item[field] = bad
            return item
        if key in BINARY:
            p = self.maps[key]
            block = "floats" if key == "perception" else self.pick(["cmd", "w", "mu"])
            if block in ("w", "mu"):
                return tick_wire.join(p, **{block: bad})
            values = list(p[block])
            values[int(self.rng.integers(len(values)))] = bad
            return tick_wire.join(p, **{block: values})
        if key not in FLOAT_FIELDS:
            return None
        m = dict(self.maps[key])
        field = self.pick(FLOAT_FIELDS[key])
        if field == "state":
            st = dict(m["state"])
            if self.rng.random() < 0.5:
                st[self.pick(["worthiness", "mutation_rate"])] = bad
            else:
                rules = np.frombuffer(st["rules"]).copy()
                rules[int(self.rng.integers(rules.size))] = bad
                st["rules"] = f8(rules)
            m["state"] = st
        elif isinstance(m[field], bytes):
            a = np.frombuffer(m[field], "<f8").copy()
            a[int(self.rng.integers(a.size))] = bad
            m[field] = f8(a)
        else:
            m[field] = bad
        return _pack(m)

    def wrong_id(self, name, key):
        if name == "check_radio":
            item = self.radio()
            field = self.pick(["to", "from"])
            item[field] = self.pick([N, N + 5, -2, 10**9] if field == "to" else [N, -1, 10**9])
            return item
        if key in BINARY:
            p = self.maps[key]
            options = {
                "perception": [("id", ME + 1), ("id", MAX_ID + 1), ("n", 4), ("n", 0),
                               ("rid", [4, 1]), ("rid", [2, 2]), ("rid", [-1, 4]),
                               ("tail", [{**_BEACON, "from": N}]), ("run", b"other"),
                               ("flags", 16), ("floats", p.get("floats", [])[:-1] + [-0.5])],
                "action": [("id", N), ("id", 2**32 - 1), ("run", b"other"),
                           ("cmd", [VMAX, VMAX]),
                           ("tail", [{"k": "req", "to": N, "what": "or"}]),
                           ("tail", [{"k": "nope", "to": 1}]), ("mu", 1.5)],
            }[key]
            field, value = self.pick(options)
            return tick_wire.join(p, **{field: value})
        m = dict(self.maps[key])
        options = {
            "pose": [("id", N), ("id", 10**7), ("run", "other")],
            "join": [("id", 10**7), ("id", -5), ("pid", 2**40)],
            "welcome": [("id", 10**7), ("n", 0), ("dim", 4), ("spin", 2), ("silence", 0.0)],
            "status": [("state", "exploded"), ("tick", -1)],
            "command": [("verb", "selfdestruct"), ("verb", "PAUSE")],
            "map": [("t", "perception"), ("t", "")],
            "bundle": [("host", "h1-9"), ("run", "other"), ("t", "actions"), ("n", 3),
                       ("ids", np.array([ME, 2], "<i4").tobytes()),
                       ("ids", np.array([2, N], "<i4").tobytes()),
                       ("rid", np.array([4, 1, 0], "<i4").tobytes()),
                       ("rid", np.array([1, 4, N], "<i4").tobytes()),
                       ("rc", np.array([2, 2], "<i4").tobytes()),
                       ("orad", f8([0.5, -0.5])), ("flags", np.array([16, 0], "u1").tobytes()),
                       ("inbox", [[ME + 1, [_BEACON]]]), ("inbox", [[ME, [{"k": "nope"}]]])],
            "actions": [("host", "h1-9"), ("run", "other"), ("ids", np.array([N], "<i4").tobytes()),
                        ("outbox", [[ME + 1, []]]), ("outbox", [[ME, [{"k": "nope"}]]]),
                        ("cmd", f8([5.0, 0.0])), ("mu", f8([2.0])), ("t", "perceptions")],
        }[key]
        field, value = self.pick(options)
        m[field] = value
        return _pack(m)

    def schema(self, name, key):
        if name == "check_radio":
            item = self.radio()
            item["k"] = self.pick(["", "Beacon", "rule", None, 3, ["beacon"], b"beacon"])
            return item
        if key in BINARY:
            field = self.pick(["magic", "version"])
            value = self.pick([b"DX", b"\x80\x81", b"DA" if key == "perception" else b"DP"]
                              if field == "magic" else [0, 2, 255])
            return tick_wire.join(self.maps[key], **{field: value})
        m = dict(self.maps[key])
        what = self.rng.integers(3)
        if what == 0:
            m["v"] = self.pick([0, 2, -1, 255, "1", None, [1], b"\x01"])
        elif what == 1:
            del m["v"]
        else:
            # ("refused" is a valid tag for JoinReply, so it is wrong only elsewhere)
            m["t"] = self.pick(["", "x", None, 1, key.upper(), b"status"] +
                               ([] if key == "welcome" else ["refused"]))
        return _pack(m)

    def deep(self, name, key):
        depth = int(self.rng.integers(20, 3000))
        if name == "check_radio":
            item = self.radio()
            value: object = None
            for _ in range(depth):
                value = [value]
            item[self.pick(sorted(item))] = value
            return item
        if self.rng.random() < 0.3:
            return _nested(depth)  # not a map (or deeper than msgpack's stack)
        if key in BINARY:  # the radio tail nested deeper than msgpack's stack
            return tick_wire.join(self.maps[key], tail=_nested(depth))
        m = dict(self.maps[key])
        field = self.pick(sorted(set(FIELDS.get(key, {"v": 0, "t": 0})) - {"mind"}))
        return _pack_raw(m, field, _nested(depth))


CATEGORIES = {  # name -> share of the 10,000 messages
    "random_bytes": 1800, "truncated": 1800, "wrong_type": 2400, "huge": 500,
    "non_finite": 1100, "wrong_id": 1000, "schema": 800, "deep": 600,
}
assert sum(CATEGORIES.values()) == TOTAL


def _corpus(seed: int):
    c = Corpus(seed)
    names = list(DECODERS)
    out = []
    for cat, count in CATEGORIES.items():
        gen, made, i = getattr(c, cat), 0, 0
        while made < count:  # round-robin over the decoders the category applies to
            name = names[i % len(names)]
            i += 1
            item = gen(name, DECODERS[name][0])
            if item is not None:
                out.append((name, cat, item))
                made += 1
    return out


def test_the_originals_are_valid():
    """The mutations start from messages every decoder accepts."""
    for key, decode in DECODERS.values():
        if key is None:
            for item in (_BEACON, _RULES):
                check_radio(dict(item), N, sent=False)
        else:
            decode(_originals()[key])


@pytest.mark.timeout(120)
def test_every_malformed_message_is_rejected_with_protocol_error():
    t0 = time.perf_counter()
    corpus = _corpus(SEED)
    assert len(corpus) == TOTAL
    sent = Counter(name for name, _, _ in corpus)
    assert set(sent) == set(DECODERS), "every decoder gets its share"
    rejected: Counter = Counter()
    reasons: Counter = Counter()
    accepted, crashed = [], []
    slowest = 0.0
    for name, cat, item in corpus:
        decode = DECODERS[name][1]
        t = time.perf_counter()
        try:
            decode(item)
        except ProtocolError as exc:
            rejected[name] += 1
            reasons[str(exc)] += 1
        except Exception as exc:  # noqa: BLE001 - exactly what must never happen
            crashed.append((name, cat, type(exc).__name__, str(exc)[:80]))
        else:
            accepted.append((name, cat, repr(item)[:120]))
        slowest = max(slowest, time.perf_counter() - t)
    assert not crashed, crashed[:10]
    assert not accepted, accepted[:10]
    assert sum(rejected.values()) == TOTAL and rejected == sent
    assert slowest < 1.0, f"one message took {slowest:.2f} s to reject"
    assert len(reasons) > 40, reasons  # the corpus reaches many different checks
    assert time.perf_counter() - t0 < 60


def test_the_corpus_is_reproducible():
    a, b = _corpus(SEED)[:300], _corpus(SEED)[:300]
    assert [(n, c, repr(x)) for n, c, x in a] == [(n, c, repr(x)) for n, c, x in b]


def test_schema_version_must_be_the_integer_1():
    m = msgpack.unpackb(_originals()["status"], raw=False)
    for v in (True, 1.0):
        with pytest.raises(ProtocolError):
            StatusMsg.decode(_pack({**m, "v": v}))
