"""Messages that cross a process boundary: msgpack maps with a schema version.

Each message type is a small dataclass with ``encode() -> bytes`` and a ``decode(data)``
classmethod that validates everything a receiver relies on (``agents.protocol.codec``
holds the rules); a failure raises :class:`ProtocolError` with a short reason, and
receivers drop the message and count the reason, they never crash. The two tick
messages (perception, action) live in ``agents.protocol.tick`` and are re-exported here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import msgpack
import numpy as np

from agents.protocol import keys
from agents.protocol.codec import (  # noqa: F401  (re-exported: the wire's one namespace)
    FLAG_ACTIVE,
    FLAG_AT_GOAL,
    FLAG_DAMAGED,
    FLAG_HIT,
    MAX_GENES,
    MAX_ID,
    MAX_INBOX,
    MAX_MESSAGE,
    MAX_NEIGHBOURS,
    MAX_OBSTACLES,
    MAX_OUTBOX,
    RADIO_KINDS,
    SCHEMA_VERSION,
    ProtocolError,
    _arr,
    _int,
    _num,
    _str,
    _unpack,
    check_radio,
    f8,
    i4,
)
from agents.protocol.tick import ActionMsg, PerceptionMsg  # noqa: F401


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

    ``state``: the agent's own checkpoint when it restarts (rules, worthiness, ...);
    ``host``: the name of the process that runs this robot among others
    (``--per-process``), whose robots' tick traffic travels in one message each way on
    ``keys.host_perception``/``keys.host_action``; None: the robot's own keys."""

    run: str
    id: int
    body: str = "sim"
    pid: int = 0
    state: dict | None = None
    host: str | None = None
    # True: the agent leaves on purpose (stopped by its launcher, a signal): the world
    # takes the robot out without counting a death
    leave: bool = False

    def encode(self) -> bytes:
        m = {"v": SCHEMA_VERSION, "t": "join", "run": self.run, "id": self.id,
             "body": self.body, "pid": self.pid, "state": _pack_state(self.state)}
        if self.host is not None:
            m["host"] = self.host
        if self.leave:
            m["leave"] = True
        return msgpack.packb(m, use_bin_type=True)

    @classmethod
    def decode(cls, data: bytes):
        m = _unpack(data, "join")
        state = m.get("state")
        host = m.get("host")
        if host is not None:
            try:
                keys.check_host(host)
            except ValueError as exc:
                raise ProtocolError(f"bad host ({exc})") from None
        leave = m.get("leave", False)
        if not isinstance(leave, bool):
            raise ProtocolError("bad leave")
        return cls(run=_str(m, "run"), id=_int(m, "id", 0, MAX_ID),
                   body=_str(m, "body", ("sim", "maxelbot")), pid=_int(m, "pid", 0, 2**31),
                   state=None if state is None else _check_state(state), host=host,
                   leave=leave)


def _pack_state(state: dict | None):
    if state is None:
        return None
    out = dict(state)
    out["rules"] = f8(state["rules"])
    return out


def genome_size_ok(size: int) -> bool:
    """A genome's size on the wire: three blocks then fr (4, 7, 10 or 13 alleles: the
    built-ins' 10 and 13, and a registered law's of up to four alleles a block)."""
    return 4 <= size <= MAX_GENES and (size - 1) % 3 == 0


def _check_state(m) -> dict:
    if not isinstance(m, dict):
        raise ProtocolError("bad state")
    rules = _arr(m, "rules", "<f8", max_count=MAX_GENES)
    if not genome_size_ok(rules.size):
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
    world: int = 0  # the world's incarnation (StatusMsg.world)

    def encode(self) -> bytes:
        return msgpack.packb({
            "v": SCHEMA_VERSION, "t": "welcome" if self.accepted else "refused", "run": self.run,
            "inc": int(self.world),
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
        if not genome_size_ok(rules.size):
            raise ProtocolError("bad rules")
        return cls(
            accepted=True, run=_str(m, "run"), id=_int(m, "id", 0, MAX_ID),
            seed=_int(m, "seed", 0, 2**63 - 1), tick=_int(m, "tick"),
            n_robots=_int(m, "n", 1, MAX_ID),
            dim=_int(m, "dim", 2, 3), mind=mind, rules=rules, spin=_int(m, "spin", 0, 1),
            worthiness=_num(m, "w", -1e9, 1e9), mutation_rate=_num(m, "mu", 0.0, 1.0),
            rules_version=_int(m, "rv", 0, 2**40), silence_timeout=_num(m, "silence", 0.05, 3600.0),
            world=_int(m, "inc", 0, 2**63 - 1) if "inc" in m else 0,
        )


# ------------------------------------------------------------------ run-wide
STATES = ("waiting", "running", "paused", "ended", "aborted")


@dataclass
class StatusMsg:
    """World -> everyone: the run's state and tick.

    world: the world process's incarnation (random, fixed for its life; 0 unknown): a
    joined agent that hears another incarnation knows its world was restarted
    (``daedalus world --resume``) and joins the new one at once. checkpoint: the tick of
    the world's newest durable checkpoint (0: none yet), the oldest tick a resumed world
    can go back to (agents keep their minds' snapshots from there on)."""

    run: str
    state: str
    tick: int
    world: int = 0
    checkpoint: int = 0

    def encode(self) -> bytes:
        return msgpack.packb({"v": SCHEMA_VERSION, "t": "status", "run": self.run,
                              "state": self.state, "tick": self.tick, "inc": self.world,
                              "ckpt": self.checkpoint}, use_bin_type=True)

    @classmethod
    def decode(cls, data: bytes):
        m = _unpack(data, "status")
        return cls(run=_str(m, "run"), state=_str(m, "state", STATES), tick=_int(m, "tick"),
                   world=_int(m, "inc", 0, 2**63 - 1) if "inc" in m else 0,
                   checkpoint=_int(m, "ckpt") if "ckpt" in m else 0)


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
