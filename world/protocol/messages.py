"""Messages that cross a process boundary: msgpack maps with a schema version.

Each message type is a small dataclass with ``encode() -> bytes`` and a ``decode(data)``
classmethod that validates everything a receiver relies on: msgpack well-formed and
bounded, the schema version, the type tag, every field's type, array sizes and shapes,
finiteness, ids in range. A failure raises :class:`ProtocolError` with a short reason;
receivers drop the message and count the reason, they never crash.

Float arrays travel as little-endian float64 bytes (exact, and far cheaper than
lists); the radio messages of the learner (``inbox``/``outbox``) are short lists of
small maps whose kinds and fields are checked here too.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import msgpack
import numpy as np

SCHEMA_VERSION = 1
MAX_MESSAGE = 4 * 1024 * 1024  # bytes
MAX_NEIGHBOURS = 4096
MAX_OBSTACLES = 65536
MAX_OUTBOX = 16
MAX_INBOX = 4096
MAX_ID = 1_000_000
MAX_GENES = 13

FLAG_HIT, FLAG_DAMAGED, FLAG_AT_GOAL, FLAG_ACTIVE = 1, 2, 4, 8
_F8 = np.dtype("<f8")


class ProtocolError(ValueError):
    """An invalid message; ``str(err)`` is a short reason used as a counter key."""


def _unpack(data: bytes, kind: str) -> dict:
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise ProtocolError("not bytes")
    if len(data) > MAX_MESSAGE:
        raise ProtocolError("too large")
    try:
        obj = msgpack.unpackb(
            bytes(data), raw=False, strict_map_key=True,
            max_array_len=MAX_INBOX * 2, max_map_len=64, max_str_len=256,
            max_bin_len=MAX_MESSAGE, max_ext_len=0,
        )
    except Exception:  # msgpack raises many types on garbage; all mean the same here
        raise ProtocolError("malformed msgpack") from None
    if not isinstance(obj, dict):
        raise ProtocolError("not a map")
    v = obj.get("v")
    if type(v) is not int or v != SCHEMA_VERSION:  # True and 1.0 are not version 1
        raise ProtocolError("schema version")
    if obj.get("t") != kind:
        raise ProtocolError(f"not a {kind}")
    return obj


def _int(obj: dict, key: str, lo: int = 0, hi: int = 2**62) -> int:
    v = obj.get(key)
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise ProtocolError(f"bad {key}")
    return v


def _num(obj: dict, key: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    v = obj.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ProtocolError(f"bad {key}")
    v = float(v)
    if not (math.isfinite(v) and lo <= v <= hi):
        raise ProtocolError(f"bad {key}")
    return v


def _str(obj: dict, key: str, choices=None) -> str:
    v = obj.get(key)
    if not isinstance(v, str) or (choices is not None and v not in choices):
        raise ProtocolError(f"bad {key}")
    return v


def _bool(obj: dict, key: str) -> bool:
    v = obj.get(key)
    if not isinstance(v, bool):
        raise ProtocolError(f"bad {key}")
    return v


def f8(a) -> bytes:
    if type(a) is np.ndarray and a.dtype == _F8 and a.flags.c_contiguous:
        return a.tobytes()
    return np.ascontiguousarray(a, dtype="<f8").tobytes()


def i4(a) -> bytes:
    return np.ascontiguousarray(a, dtype="<i4").tobytes()


_ITEMSIZE = {"<f8": 8, "<i4": 4, "i1": 1}
_LITTLE = sys.byteorder == "little"


def _arr(obj: dict, key: str, dtype: str, count: int | None = None, finite: bool = True,
         max_count: int = MAX_OBSTACLES * 3) -> np.ndarray:
    """A read-only array from a bin field, checked for size, count and finiteness."""
    raw = obj.get(key)
    if type(raw) is not bytes:
        raise ProtocolError(f"bad {key}")
    n, rem = divmod(len(raw), _ITEMSIZE[dtype])
    if rem or (count is not None and n != count):
        raise ProtocolError(f"bad {key} size")
    if n > max_count:
        raise ProtocolError(f"{key} too long")
    a = np.frombuffer(raw, dtype=dtype)
    if not _LITTLE:
        a = a.astype(a.dtype.newbyteorder("="))
    if finite and n and dtype == "<f8":
        s = float(a.sum())  # NaN or inf anywhere (or absurd magnitudes) make this non-finite
        if not math.isfinite(s):
            raise ProtocolError(f"non-finite {key}")
    return a


# ------------------------------------------------------------------ radio messages
# kind -> {field: (type, lo, hi)}; "g" (genome values) is a bin of float64.
RADIO_KINDS = {
    "beacon": {"w": (float, -1e9, 1e9), "mu": (float, 0.0, 1.0), "mv": (bool,),
               "rv": (int, 0, 2**40)},
    "req": {"what": (str, ("or", "rr", "gr", "all"))},
    "rules": {"what": (str, ("or", "rr", "gr", "all")), "g": (bytes, MAX_GENES),
              "mu": (float, 0.0, 1.0), "w": (float, -1e9, 1e9), "rv": (int, 0, 2**40)},
    "warn": {"mu": (float, 0.0, 1.0)},
    "credit": {"amt": (float, 0.0, 1e6), "rv": (int, 0, 2**40)},
}


def check_radio(item, n_robots: int, sent: bool) -> dict:
    """Validate one radio message map; ``sent``: from an outbox (no 'from' needed)."""
    if not isinstance(item, dict):
        raise ProtocolError("radio not a map")
    kind = item.get("k")
    spec = RADIO_KINDS.get(kind) if isinstance(kind, str) else None
    if spec is None:
        raise ProtocolError("radio kind")
    to = item.get("to")
    if isinstance(to, bool) or not isinstance(to, int) or not -1 <= to < n_robots:
        raise ProtocolError("radio to")
    out = {"k": kind, "to": to}
    if not sent:
        out["from"] = _int(item, "from", 0, n_robots - 1)
    for name, rule in spec.items():
        typ = rule[0]
        if typ is float:
            out[name] = _num(item, name, rule[1], rule[2])
        elif typ is int:
            out[name] = _int(item, name, rule[1], rule[2])
        elif typ is bool:
            out[name] = _bool(item, name)
        elif typ is str:
            out[name] = _str(item, name, rule[1])
        else:
            a = _arr(item, name, "<f8", max_count=rule[1])
            out[name] = a
    return out


def _radio_list(obj: dict, key: str, n_robots: int, sent: bool, limit: int) -> list[dict]:
    items = obj.get(key, [])
    if not isinstance(items, list) or len(items) > limit:
        raise ProtocolError(f"bad {key}")
    return [check_radio(it, n_robots, sent) for it in items]


def _pack_radio(items: list[dict]) -> list[dict]:
    out = []
    for it in items:
        m = dict(it)
        if "g" in m:
            m["g"] = f8(m["g"])
        out.append(m)
    return out


# ------------------------------------------------------------------ tick messages
@dataclass
class PerceptionMsg:
    """World -> agent ``id`` at ``tick``: what the robot senses, and its inbox.

    vel, goal: ``(D,)``; robot_id ``(K,)``; robot_rel ``(K, D)``; robot_spin ``(K,)``;
    obstacle_rel ``(L, D)``; obstacle_radius ``(L,)``; flags: bit set of FLAG_*;
    paused: the operator paused the run (the agent must hold still).
    """

    run: str
    tick: int
    id: int
    n_robots: int
    vel: np.ndarray
    goal: np.ndarray
    robot_id: np.ndarray
    robot_rel: np.ndarray
    robot_spin: np.ndarray
    obstacle_rel: np.ndarray
    obstacle_radius: np.ndarray
    flags: int
    stage: int
    inbox: list = field(default_factory=list)
    paused: bool = False

    def encode(self) -> bytes:
        return msgpack.packb({
            "v": SCHEMA_VERSION, "t": "perception", "run": self.run, "tick": self.tick,
            "id": self.id, "n": self.n_robots, "vel": f8(self.vel), "goal": f8(self.goal),
            "rid": i4(self.robot_id), "rrel": f8(self.robot_rel),
            "rspin": np.ascontiguousarray(self.robot_spin, dtype="i1").tobytes(),
            "orel": f8(self.obstacle_rel), "orad": f8(self.obstacle_radius),
            "flags": self.flags, "stage": self.stage, "inbox": _pack_radio(self.inbox),
            "paused": self.paused,
        }, use_bin_type=True)

    @classmethod
    def decode(cls, data: bytes, run: str | None = None, agent_id: int | None = None):
        m = _unpack(data, "perception")
        r = _str(m, "run")
        if run is not None and r != run:
            raise ProtocolError("wrong run")
        ident = _int(m, "id", 0, MAX_ID)
        if agent_id is not None and ident != agent_id:
            raise ProtocolError("wrong id")
        n = _int(m, "n", 1, MAX_ID)
        vel = _arr(m, "vel", "<f8")
        dim = vel.size
        if dim not in (2, 3):
            raise ProtocolError("bad vel size")
        goal = _arr(m, "goal", "<f8", dim)
        rid = _arr(m, "rid", "<i4", max_count=MAX_NEIGHBOURS)
        k = rid.size
        if k:
            ids = rid.tolist()
            if ids[0] < 0 or ids[-1] >= n or any(a >= b for a, b in zip(ids, ids[1:])):
                raise ProtocolError("bad rid")
        rid = rid.astype(np.int64)
        rrel = _arr(m, "rrel", "<f8", k * dim).reshape(k, dim)
        rspin = _arr(m, "rspin", "i1", k)
        orad = _arr(m, "orad", "<f8")
        if orad.size and float(orad.min()) <= 0.0:
            raise ProtocolError("bad orad")
        orel = _arr(m, "orel", "<f8", orad.size * dim).reshape(orad.size, dim)
        return cls(
            run=r, tick=_int(m, "tick"), id=ident, n_robots=n, vel=vel, goal=goal,
            robot_id=rid, robot_rel=rrel, robot_spin=rspin, obstacle_rel=orel,
            obstacle_radius=orad, flags=_int(m, "flags", 0, 15), stage=_int(m, "stage", 0, 1000),
            inbox=_radio_list(m, "inbox", n, sent=False, limit=MAX_INBOX),
            paused=_bool(m, "paused"),
        )


@dataclass
class ActionMsg:
    """Agent ``id`` -> world for ``tick``: the velocity command ``(D,)``, the outbox,
    and the robot's self-report (worthiness, mutation rate, rules version, stuck)."""

    run: str
    tick: int
    id: int
    command: np.ndarray
    outbox: list = field(default_factory=list)
    worthiness: float = 1000.0
    mutation_rate: float = 0.0
    rules_version: int = 0
    stuck: bool = False

    def encode(self) -> bytes:
        return msgpack.packb({
            "v": SCHEMA_VERSION, "t": "action", "run": self.run, "tick": self.tick,
            "id": self.id, "cmd": f8(self.command), "outbox": _pack_radio(self.outbox),
            "w": float(self.worthiness), "mu": float(self.mutation_rate),
            "rv": int(self.rules_version), "stuck": bool(self.stuck),
        }, use_bin_type=True)

    @classmethod
    def decode(cls, data: bytes, run: str, n_robots: int, dim: int, vmax: float):
        m = _unpack(data, "action")
        if _str(m, "run") != run:
            raise ProtocolError("wrong run")
        cmd = _arr(m, "cmd", "<f8", dim)
        if float(np.sqrt((cmd * cmd).sum())) > vmax * (1.0 + 1e-6):
            raise ProtocolError("command above vmax")
        return cls(
            run=run, tick=_int(m, "tick"), id=_int(m, "id", 0, n_robots - 1), command=cmd,
            outbox=_radio_list(m, "outbox", n_robots, sent=True, limit=MAX_OUTBOX),
            worthiness=_num(m, "w", -1e9, 1e9), mutation_rate=_num(m, "mu", 0.0, 1.0),
            rules_version=_int(m, "rv", 0, 2**40), stuck=_bool(m, "stuck"),
        )


@dataclass
class PoseMsg:
    """Hardware body -> world: the measured pose of robot ``id`` at ``tick``."""

    run: str
    tick: int
    id: int
    pos: np.ndarray
    vel: np.ndarray

    def encode(self) -> bytes:
        return msgpack.packb({"v": SCHEMA_VERSION, "t": "pose", "run": self.run,
                              "tick": self.tick, "id": self.id, "pos": f8(self.pos),
                              "vel": f8(self.vel)}, use_bin_type=True)

    @classmethod
    def decode(cls, data: bytes, run: str, n_robots: int, dim: int):
        m = _unpack(data, "pose")
        if _str(m, "run") != run:
            raise ProtocolError("wrong run")
        return cls(run=run, tick=_int(m, "tick"), id=_int(m, "id", 0, n_robots - 1),
                   pos=_arr(m, "pos", "<f8", dim), vel=_arr(m, "vel", "<f8", dim))


# ------------------------------------------------------------------ joining
@dataclass
class JoinRequest:
    """Agent -> world (query payload): robot ``id`` asks to join with a body kind.

    ``state``: the agent's own checkpoint when it restarts (rules, worthiness, ...)."""

    run: str
    id: int
    body: str = "sim"
    pid: int = 0
    state: dict | None = None

    def encode(self) -> bytes:
        return msgpack.packb({"v": SCHEMA_VERSION, "t": "join", "run": self.run,
                              "id": self.id, "body": self.body, "pid": self.pid,
                              "state": _pack_state(self.state)}, use_bin_type=True)

    @classmethod
    def decode(cls, data: bytes):
        m = _unpack(data, "join")
        state = m.get("state")
        return cls(run=_str(m, "run"), id=_int(m, "id", 0, MAX_ID),
                   body=_str(m, "body", ("sim", "maxelbot")), pid=_int(m, "pid", 0, 2**31),
                   state=None if state is None else _check_state(state))


def _pack_state(state: dict | None):
    if state is None:
        return None
    out = dict(state)
    out["rules"] = f8(state["rules"])
    return out


def _check_state(m) -> dict:
    if not isinstance(m, dict):
        raise ProtocolError("bad state")
    rules = _arr(m, "rules", "<f8", max_count=MAX_GENES)
    if rules.size not in (10, 13):
        raise ProtocolError("bad state rules")
    return {"rules": rules, "worthiness": _num(m, "worthiness", -1e9, 1e9),
            "mutation_rate": _num(m, "mutation_rate", 0.0, 1.0),
            "rules_version": _int(m, "rules_version", 0, 2**40), "tick": _int(m, "tick")}


@dataclass
class JoinReply:
    """World -> agent: accepted (with everything the mind needs) or refused (reason)."""

    accepted: bool
    run: str
    id: int
    reason: str = ""
    seed: int = 0
    tick: int = 0
    n_robots: int = 0
    dim: int = 2
    mind: dict = field(default_factory=dict)
    rules: np.ndarray | None = None
    spin: int = 0
    worthiness: float = 1000.0
    mutation_rate: float = 0.0
    rules_version: int = 0
    silence_timeout: float = 3.0

    def encode(self) -> bytes:
        return msgpack.packb({
            "v": SCHEMA_VERSION, "t": "welcome" if self.accepted else "refused", "run": self.run,
            "id": self.id, "reason": self.reason, "seed": self.seed, "tick": self.tick,
            "n": self.n_robots, "dim": self.dim, "mind": self.mind,
            "rules": f8(self.rules if self.rules is not None else []), "spin": self.spin,
            "w": float(self.worthiness), "mu": float(self.mutation_rate),
            "rv": int(self.rules_version), "silence": float(self.silence_timeout),
        }, use_bin_type=True)

    @classmethod
    def decode(cls, data: bytes):
        try:
            m = _unpack(data, "welcome")
        except ProtocolError:
            m = _unpack(data, "refused")
            return cls(accepted=False, run=_str(m, "run"), id=_int(m, "id", 0, MAX_ID),
                       reason=_str(m, "reason"))
        mind = m.get("mind")
        if not isinstance(mind, dict):
            raise ProtocolError("bad mind")
        rules = _arr(m, "rules", "<f8", max_count=MAX_GENES)
        if rules.size not in (10, 13):
            raise ProtocolError("bad rules")
        return cls(
            accepted=True, run=_str(m, "run"), id=_int(m, "id", 0, MAX_ID),
            seed=_int(m, "seed", 0, 2**63 - 1), tick=_int(m, "tick"),
            n_robots=_int(m, "n", 1, MAX_ID),
            dim=_int(m, "dim", 2, 3), mind=mind, rules=rules, spin=_int(m, "spin", 0, 1),
            worthiness=_num(m, "w", -1e9, 1e9), mutation_rate=_num(m, "mu", 0.0, 1.0),
            rules_version=_int(m, "rv", 0, 2**40), silence_timeout=_num(m, "silence", 0.05, 3600.0),
        )


# ------------------------------------------------------------------ run-wide
STATES = ("waiting", "running", "paused", "ended", "aborted")


@dataclass
class StatusMsg:
    """World -> everyone: the run's state and tick."""

    run: str
    state: str
    tick: int

    def encode(self) -> bytes:
        return msgpack.packb({"v": SCHEMA_VERSION, "t": "status", "run": self.run,
                              "state": self.state, "tick": self.tick}, use_bin_type=True)

    @classmethod
    def decode(cls, data: bytes):
        m = _unpack(data, "status")
        return cls(run=_str(m, "run"), state=_str(m, "state", STATES), tick=_int(m, "tick"))


VERBS = ("pause", "resume", "stop", "abort")


@dataclass
class CommandMsg:
    """Operator -> world and agents."""

    run: str
    verb: str
    operator: str = "operator"
    reason: str = ""

    def encode(self) -> bytes:
        return msgpack.packb({"v": SCHEMA_VERSION, "t": "command", "run": self.run,
                              "verb": self.verb, "operator": self.operator,
                              "reason": self.reason}, use_bin_type=True)

    @classmethod
    def decode(cls, data: bytes):
        m = _unpack(data, "command")
        return cls(run=_str(m, "run"), verb=_str(m, "verb", VERBS), operator=_str(m, "operator"),
                   reason=_str(m, "reason"))


def encode_map(kind: str, payload: dict) -> bytes:
    """A versioned map of ``kind`` (telemetry); arrays must already be bytes or lists."""
    return msgpack.packb({"v": SCHEMA_VERSION, "t": kind, **payload}, use_bin_type=True)


def decode_map(data: bytes, kind: str) -> dict:
    return _unpack(data, kind)
