"""The two messages of every tick: the world's perception, the agent's action.

They cross a process boundary a hundred times a tick, so their codecs avoid numpy on
the hot side: a hundred agent processes share two cores, every tick runs with cold
caches, and a numpy call on a tiny array then costs about ten times its warm price
(measured: a bare decode + encode with numpy halved the lockstep rate at 100 agents).

- :func:`read_perception` validates a perception into plain Python values
  (:class:`PerceptionView`); it is the one validator: ``PerceptionMsg.decode`` builds
  its arrays from the same view.
- :func:`encode_perceptions` encodes every robot's perception from the world's batch
  arrays with byte slicing, byte-identical to ``PerceptionMsg(...).encode()``.
- ``ActionMsg.decode`` reads the command as Python floats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import msgpack
import numpy as np

from agents.protocol.codec import (
    MAX_ID,
    MAX_INBOX,
    MAX_NEIGHBOURS,
    MAX_OUTBOX,
    SCHEMA_VERSION,
    ProtocolError,
    _bool,
    _floats,
    _int,
    _ints,
    _num,
    _pack_radio,
    _radio_list,
    _str,
    _unpack,
    f8,
    f8_bytes,
    i4,
)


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
    m = _unpack(data, "perception")
    r = _str(m, "run")
    if run is not None and r != run:
        raise ProtocolError("wrong run")
    ident = _int(m, "id", 0, MAX_ID)
    if agent_id is not None and ident != agent_id:
        raise ProtocolError("wrong id")
    n = _int(m, "n", 1, MAX_ID)
    vel = _floats(m, "vel")
    dim = len(vel)
    if dim not in (2, 3):
        raise ProtocolError("bad vel size")
    goal = _floats(m, "goal", dim)
    rid = _ints(m, "rid", 4, max_count=MAX_NEIGHBOURS)
    k = len(rid)
    if k and (rid[0] < 0 or rid[-1] >= n or any(a >= b for a, b in zip(rid, rid[1:]))):
        raise ProtocolError("bad rid")
    rrel = _floats(m, "rrel", k * dim)
    rspin = _ints(m, "rspin", 1, k)
    orad = _floats(m, "orad")
    if orad and min(orad) <= 0.0:
        raise ProtocolError("bad orad")
    orel = _floats(m, "orel", len(orad) * dim)
    return PerceptionView(
        run=r, tick=_int(m, "tick"), id=ident, n_robots=n, dim=dim, vel=vel, goal=goal,
        robot_id=rid, robot_rel=rrel, robot_spin=rspin, obstacle_rel=orel,
        obstacle_radius=orad, flags=_int(m, "flags", 0, 15), stage=_int(m, "stage", 0, 1000),
        inbox=_radio_list(m, "inbox", n, sent=False, limit=MAX_INBOX),
        paused=_bool(m, "paused"),
    )


def encode_perceptions(run: str, tick: int, n_robots: int, p, flags, ids, inboxes: dict,
                       paused: bool = False) -> list[bytes]:
    """Perception bytes of robots ``ids`` (ascending ints) from one env's batch perception.

    ``p``: a ``Perception`` of N robots whose neighbour lists are packed at the front
    (``robot_id >= 0`` first, then -1 padding; obstacles likewise by radius > 0);
    ``flags``: ``(N,)`` ints; ``inboxes``: id -> radio messages. Every message equals
    ``PerceptionMsg(...).encode()`` byte for byte (tests/test_protocol.py)."""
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
    v8 = dim * 8
    out = []
    for k in ids:
        c, oc = counts[k], ocounts[k]
        r0, o0 = k * kmax, k * lmax
        out.append(msgpack.packb({
            "v": SCHEMA_VERSION, "t": "perception", "run": run, "tick": tick, "id": k,
            "n": n_robots, "vel": vel[k * v8:(k + 1) * v8], "goal": goal[k * v8:(k + 1) * v8],
            "rid": rid[r0 * 4:(r0 + c) * 4], "rrel": rrel[r0 * v8:(r0 + c) * v8],
            "rspin": rspin[r0:r0 + c], "orel": orel[o0 * v8:(o0 + oc) * v8],
            "orad": orad[o0 * 8:(o0 + oc) * 8], "flags": flags[k], "stage": stage[k],
            "inbox": _pack_radio(inboxes.get(k, [])), "paused": paused,
        }, use_bin_type=True))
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
        return msgpack.packb({
            "v": SCHEMA_VERSION, "t": "action", "run": self.run, "tick": self.tick,
            "id": self.id, "cmd": f8_bytes(self.command), "outbox": _pack_radio(self.outbox),
            "w": float(self.worthiness), "mu": float(self.mutation_rate),
            "rv": int(self.rules_version), "stuck": bool(self.stuck),
        }, use_bin_type=True)

    @classmethod
    def decode(cls, data: bytes, run: str, n_robots: int, dim: int, vmax: float):
        m = _unpack(data, "action")
        if _str(m, "run") != run:
            raise ProtocolError("wrong run")
        cmd = _floats(m, "cmd", dim)
        if math.sqrt(sum(c * c for c in cmd)) > vmax * (1.0 + 1e-6):
            raise ProtocolError("command above vmax")
        return cls(
            run=run, tick=_int(m, "tick"), id=_int(m, "id", 0, n_robots - 1), command=cmd,
            outbox=_radio_list(m, "outbox", n_robots, sent=True, limit=MAX_OUTBOX),
            worthiness=_num(m, "w", -1e9, 1e9), mutation_rate=_num(m, "mu", 0.0, 1.0),
            rules_version=_int(m, "rv", 0, 2**40), stuck=_bool(m, "stuck"),
        )
