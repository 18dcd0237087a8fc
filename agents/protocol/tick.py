"""The two messages of every tick: the world's perception, the agent's action.

They cross a process boundary a hundred times a tick, so they are not msgpack maps but
fixed-layout binary records (little-endian), read with one ``struct`` unpack of a
header and one cast per array: with a hundred agent processes on two cores every tick
runs with cold caches, and every Python step of the decoder (a map's keys, a dozen
field checks) then costs many times its warm price (docs/distributed.md, "The tick
messages"). They check the same rules the msgpack messages do (``codec``): sizes,
ranges, finiteness, ids, the run; the radio messages they carry (inbox, outbox) stay
msgpack maps, in a tail checked by ``codec.check_radio``.

Perception, ``PERCEPTION`` then the body::

    magic "DP", version, dim D, flags, paused, stage, run bytes, neighbours K,
    obstacles L, tick, id, n robots, inbox bytes
    run (UTF-8) | float64: vel D, goal D, robot_rel K*D, obstacle_rel L*D,
    obstacle_radius L | int32: robot_id K | int8: robot_spin K | inbox (msgpack list)

Action, ``ACTION`` then the body::

    magic "DA", version, dim D, stuck, run bytes, tick, id, worthiness, mutation rate,
    rules version, outbox bytes
    run (UTF-8) | float64: command D | outbox (msgpack list)

- :func:`read_perception` validates a perception into plain Python values
  (:class:`PerceptionView`); it is the one validator: ``PerceptionMsg.decode`` builds
  its arrays from the same view.
- :func:`encode_perceptions` encodes every robot's perception from the world's batch
  arrays with byte slicing, byte-identical to ``PerceptionMsg(...).encode()``.
- ``ActionMsg.decode`` reads the command as Python floats.
"""

from __future__ import annotations

import math
import struct
import sys
from dataclasses import dataclass, field

import msgpack
import numpy as np

from agents.protocol.codec import (
    MAX_ID,
    MAX_INBOX,
    MAX_MESSAGE,
    MAX_NEIGHBOURS,
    MAX_OBSTACLES,
    MAX_OUTBOX,
    ProtocolError,
    _pack_radio,
    _radio_list,
    _unpack_list,
    f8,
    f8_bytes,
    i4,
)

TICK_VERSION = 1  # the layout of the two binary tick records
PERCEPTION = struct.Struct("<2sBBBBHHHIqIII")
ACTION = struct.Struct("<2sBBBxHqIddQI")
_PH, _AH = PERCEPTION.size, ACTION.size
TICK_AT = _TICK_AT = struct.calcsize("<2sBBBxH")  # where an action's tick sits
_TICK = struct.Struct("<q")
MAX_RUN = 256  # bytes of a run name on the wire
MAX_TICK = 2**62
# The arrays are read by casting the bytes in place: the wire is little-endian.
_LITTLE = sys.byteorder == "little"


def _record(data, layout: struct.Struct, tag: bytes, what: str) -> tuple[bytes, tuple]:
    """``(data as bytes, header values)`` of a tick record of kind ``what`` (e.g. "an
    action"), its size bounded, its tag and layout version checked."""
    if type(data) is not bytes:
        if not isinstance(data, (bytearray, memoryview)):
            raise ProtocolError("not bytes")
        data = bytes(data)
    if len(data) < layout.size:
        raise ProtocolError(f"short {what.split()[-1]}")
    if len(data) > MAX_MESSAGE:
        raise ProtocolError("too large")
    head = layout.unpack_from(data)
    if head[0] != tag:
        raise ProtocolError(f"not {what}")
    if head[1] != TICK_VERSION:
        raise ProtocolError("schema version")
    return data, head


def _run_of(data: bytes, start: int, end: int, run: str | None) -> str:
    try:
        r = data[start:end].decode()
    except UnicodeDecodeError:
        raise ProtocolError("bad run") from None
    if run is not None and r != run:
        raise ProtocolError("wrong run")
    return r


def _finite_fields(floats: list, bounds, names) -> None:
    """The finiteness rule of every float field (``codec._finite``): each field's
    left-to-right sum is finite."""
    for (a, b), name in zip(bounds, names):
        if b > a and not math.isfinite(sum(floats[a:b])):
            raise ProtocolError(f"non-finite {name}")


def _tail(items: list) -> bytes:
    return msgpack.packb(_pack_radio(items), use_bin_type=True) if items else b""


def _perception_bytes(run: bytes, tick: int, ident: int, n: int, dim: int, flags: int,
                      stage: int, paused: bool, k: int, m: int, *body: bytes) -> bytes:
    """``body``: the float64 block, robot ids, spins and the inbox tail, as bytes."""
    return b"".join((PERCEPTION.pack(b"DP", TICK_VERSION, dim, flags, paused, stage,
                                     len(run), k, m, tick, ident, n, len(body[-1])),
                     run, *body))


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
        k, m = len(self.robot_id), len(self.obstacle_radius)
        floats = b"".join((f8(self.vel), f8(self.goal), f8(self.robot_rel),
                           f8(self.obstacle_rel), f8(self.obstacle_radius)))
        return _perception_bytes(
            self.run.encode(), self.tick, self.id, self.n_robots, len(self.vel), self.flags,
            self.stage, self.paused, k, m, floats, i4(self.robot_id),
            np.ascontiguousarray(self.robot_spin, dtype="i1").tobytes(), _tail(self.inbox))

    @classmethod
    def decode(cls, data: bytes, run: str | None = None, agent_id: int | None = None):
        return cls.of_view(read_perception(data, run, agent_id))

    @classmethod
    def of_view(cls, v: PerceptionView) -> PerceptionMsg:
        d, k, m = v.dim, len(v.robot_id), len(v.obstacle_radius)
        return cls(
            run=v.run, tick=v.tick, id=v.id, n_robots=v.n_robots, vel=np.array(v.vel),
            goal=np.array(v.goal), robot_id=np.array(v.robot_id, np.int64),
            robot_rel=np.array(v.robot_rel, np.float64).reshape(k, d),
            robot_spin=np.array(v.robot_spin, np.int8),
            obstacle_rel=np.array(v.obstacle_rel, np.float64).reshape(m, d),
            obstacle_radius=np.array(v.obstacle_radius, np.float64), flags=v.flags,
            stage=v.stage, inbox=v.inbox, paused=v.paused,
        )


@dataclass(slots=True)
class PerceptionView:
    """A validated perception as Python values. ``robot_rel`` and ``obstacle_rel`` are
    flat: ``K * D`` and ``L * D`` floats, row after row."""

    run: str
    tick: int
    id: int
    n_robots: int
    dim: int
    vel: list
    goal: list
    robot_id: list
    robot_rel: list
    robot_spin: list
    obstacle_rel: list
    obstacle_radius: list
    flags: int
    stage: int
    inbox: list
    paused: bool


def read_perception(data: bytes, run: str | None = None,
                    agent_id: int | None = None) -> PerceptionView:
    """Validate a perception message (raises :class:`ProtocolError`)."""
    data, head = _record(data, PERCEPTION, b"DP", "a perception")
    size = len(data)
    _, _, dim, flags, paused, stage, rlen, k, m, tick, ident, n, ilen = head
    if dim != 2 and dim != 3:
        raise ProtocolError("bad dim")
    if not (1 <= n <= MAX_ID and ident <= MAX_ID):
        raise ProtocolError("bad n or id")
    if agent_id is not None and ident != agent_id:
        raise ProtocolError("wrong id")
    if not (0 <= tick <= MAX_TICK and flags <= 15 and paused <= 1 and stage <= 1000):
        raise ProtocolError("bad tick, flags, paused or stage")
    if k > MAX_NEIGHBOURS or m > MAX_OBSTACLES or rlen > MAX_RUN:
        raise ProtocolError("too many neighbours or obstacles")
    o = _PH + rlen
    nf = dim * (2 + k + m) + m
    o_rid = o + 8 * nf
    o_spin = o_rid + 4 * k
    o_tail = o_spin + k
    if o_tail + ilen != size:
        raise ProtocolError("bad perception size")
    r = _run_of(data, _PH, o, run)
    view = memoryview(data)
    f = (view[o:o_rid].cast("d").tolist() if _LITTLE
         else list(struct.unpack_from(f"<{nf}d", data, o)))
    d2, rr, ro = 2 * dim, 2 * dim + k * dim, 2 * dim + (k + m) * dim
    _finite_fields(f, ((0, dim), (dim, d2), (d2, rr), (rr, ro), (ro, nf)),
                   ("vel", "goal", "rrel", "orel", "orad"))
    rid = (view[o_rid:o_spin].cast("i").tolist() if _LITTLE
           else list(struct.unpack_from(f"<{k}i", data, o_rid)))
    if k and (rid[0] < 0 or rid[-1] >= n or any(a >= b for a, b in zip(rid, rid[1:]))):
        raise ProtocolError("bad rid")
    orad = f[ro:]
    if m and min(orad) <= 0.0:
        raise ProtocolError("bad orad")
    inbox = (_radio_list({"i": _unpack_list(data[o_tail:], "inbox", MAX_INBOX)}, "i", n,
                         sent=False, limit=MAX_INBOX) if ilen else [])
    return PerceptionView(
        run=r, tick=tick, id=ident, n_robots=n, dim=dim, vel=f[:dim], goal=f[dim:d2],
        robot_id=rid, robot_rel=f[d2:rr], robot_spin=view[o_spin:o_tail].cast("b").tolist(),
        obstacle_rel=f[rr:ro], obstacle_radius=orad, flags=flags, stage=stage, inbox=inbox,
        paused=bool(paused))


def encode_perceptions(run: str, tick: int, n_robots: int, p, flags, ids, inboxes: dict,
                       paused: bool = False) -> list[bytes]:
    """Perception bytes of robots ``ids`` (ascending ints) from one env's batch perception.

    ``p``: a ``Perception`` of N robots whose neighbour lists are packed at the front
    (``robot_id >= 0`` first, then -1 padding; obstacles likewise by radius > 0);
    ``flags``: ``(N,)`` ints; ``inboxes``: id -> radio messages. Every message equals
    ``PerceptionMsg(...).encode()`` byte for byte (tests/test_tick_codec.py)."""
    n, kmax, dim = p.robot_rel.shape
    lmax = p.obstacle_rel.shape[1]
    counts = (p.robot_id >= 0).sum(axis=1).tolist()
    ocounts = (p.obstacle_radius > 0).sum(axis=1).tolist()
    vel = f8(p.velocity)
    goal = f8(p.goal)
    rid = i4(p.robot_id)
    rrel = f8(p.robot_rel)
    rspin = np.ascontiguousarray(p.robot_spin, dtype="i1").tobytes()
    orel = f8(p.obstacle_rel)
    orad = f8(p.obstacle_radius)
    flags = np.asarray(flags).tolist()
    stage = np.asarray(p.stage).tolist()
    run_b = run.encode()
    v8 = dim * 8
    out = []
    for k in ids:
        c, oc = counts[k], ocounts[k]
        r0, o0 = k * kmax, k * lmax
        floats = b"".join((vel[k * v8:(k + 1) * v8], goal[k * v8:(k + 1) * v8],
                           rrel[r0 * v8:(r0 + c) * v8], orel[o0 * v8:(o0 + oc) * v8],
                           orad[o0 * 8:(o0 + oc) * 8]))
        out.append(_perception_bytes(run_b, tick, k, n_robots, dim, flags[k], stage[k], paused,
                                     c, oc, floats, rid[r0 * 4:(r0 + c) * 4],
                                     rspin[r0:r0 + c], _tail(inboxes.get(k, []))))
    return out


@dataclass
class ActionMsg:
    """Agent ``id`` -> world for ``tick``: the velocity command (``D`` floats: an array or
    a list; a list when decoded), the outbox, and the robot's self-report (worthiness,
    mutation rate, rules version, stuck)."""

    run: str
    tick: int
    id: int
    command: np.ndarray | list
    outbox: list = field(default_factory=list)
    worthiness: float = 1000.0
    mutation_rate: float = 0.0
    rules_version: int = 0
    stuck: bool = False

    def encode(self) -> bytes:
        cmd = f8_bytes(self.command)
        run, tail = self.run.encode(), _tail(self.outbox)
        return b"".join((ACTION.pack(b"DA", TICK_VERSION, len(cmd) // 8, bool(self.stuck),
                                     len(run), self.tick, self.id, float(self.worthiness),
                                     float(self.mutation_rate), int(self.rules_version),
                                     len(tail)), run, cmd, tail))

    @classmethod
    def decode(cls, data: bytes, run: str, n_robots: int, dim: int, vmax: float):
        data, head = _record(data, ACTION, b"DA", "an action")
        size = len(data)
        _, _, d, stuck, rlen, tick, ident, w, mu, rv, olen = head
        if d != dim:
            raise ProtocolError("bad cmd size")
        if rlen > MAX_RUN or _AH + rlen + 8 * dim + olen != size:
            raise ProtocolError("bad action size")
        o = _AH + rlen
        _run_of(data, _AH, o, run)
        if not (0 <= tick <= MAX_TICK and ident < n_robots):
            raise ProtocolError("bad tick or id")
        if not (-1e9 <= w <= 1e9 and 0.0 <= mu <= 1.0 and rv <= 2**40 and stuck <= 1):
            raise ProtocolError("bad worthiness, mutation rate, rules version or stuck")
        cmd = (memoryview(data)[o:o + 8 * dim].cast("d").tolist() if _LITTLE
               else list(struct.unpack_from(f"<{dim}d", data, o)))
        if not math.isfinite(sum(cmd)):
            raise ProtocolError("non-finite cmd")
        if math.sqrt(sum(c * c for c in cmd)) > vmax * (1.0 + 1e-6):
            raise ProtocolError("command above vmax")
        outbox = (_radio_list({"o": _unpack_list(data[o + 8 * dim:], "outbox", MAX_OUTBOX)},
                              "o", n_robots, sent=True, limit=MAX_OUTBOX) if olen else [])
        return cls(run=run, tick=tick, id=ident, command=cmd, outbox=outbox, worthiness=w,
                   mutation_rate=mu, rules_version=rv, stuck=bool(stuck))


class ActionBuffer:
    """One robot's action record with an empty outbox, built once: a tick writes only its
    number and the command into it (the plain tick path, whose self-report stays fixed).
    ``encode(tick, command)`` equals ``ActionMsg(run, tick, id, command, worthiness=w,
    mutation_rate=mu, rules_version=rv).encode()`` byte for byte."""

    def __init__(self, run: str, ident: int, dim: int, worthiness: float,
                 mutation_rate: float, rules_version: int) -> None:
        self._buf = bytearray(ActionMsg(run, 0, ident, [0.0] * dim, worthiness=worthiness,
                                        mutation_rate=mutation_rate,
                                        rules_version=rules_version).encode())
        self._cmd_at = _AH + len(run.encode())
        self._cmd = struct.Struct(f"<{dim}d").pack_into

    def encode(self, tick: int, command: list) -> bytes:
        buf = self._buf
        _TICK.pack_into(buf, _TICK_AT, tick)
        self._cmd(buf, self._cmd_at, *command)
        return bytes(buf)
