"""One message per host per tick: the tick traffic of K robots run by one process.

A host (``daedalus agent --ids``, ``daedalus launch --per-process K``) runs several
robots in one OS process. The world still filters every robot's perception (range,
occlusion, radio) exactly as for a robot of its own process; a bundle carries the
host's robots' perceptions as columns one way and their actions as columns the other,
and each side checks every row by the rules of the per-robot codec
(:func:`agents.protocol.tick.read_perception`, ``ActionMsg.decode``), so a robot gets
the same validated values either way and cannot tell which host runs it
(tests/test_bundle_columns.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import msgpack
import numpy as np

from agents.perception import Perception
from agents.protocol.codec import (
    FLAG_ACTIVE,
    FLAG_AT_GOAL,
    FLAG_DAMAGED,
    FLAG_HIT,
    MAX_ID,
    MAX_INBOX,
    MAX_NEIGHBOURS,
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
from agents.protocol.tick import ActionMsg, PerceptionView

KINDS = ("perceptions", "actions")
MAX_ROBOTS = 4096  # robots of one host


# ------------------------------------------------------------------ columnar perceptions
# A host's perceptions travel as columns too: the world slices them out of its batch
# perception with a few array operations (a msgpack map per robot was the largest piece
# of the world's serial part at 10,000 robots), the host validates the columns with a
# few more and hands each robot the same validated values a message of its own gives.
def encode_perceptions_columnar(run: str, tick: int, host: str, n_robots: int, p, flags,
                                ids: list[int], inboxes: dict, paused: bool = False) -> bytes:
    """The perceptions of robots ``ids`` (ascending) as one columnar bundle, from one
    environment's batch perception ``p`` (neighbour lists packed at the front, as
    ``agents.protocol.tick.encode_perceptions`` takes them) and ``flags (N,)``: ids
    int32 (K,); vel, goal float64 (K, D); per robot its neighbour count ``rc`` and
    obstacle count ``oc`` (int32), the neighbours' ids (int32), offsets (float64, D
    each) and spins (int8) one robot after another, likewise the obstacles' offsets and
    radii; flags uint8, stage int32; the inboxes of the robots that have one as
    ``[[id, [radio...]], ...]``."""
    sel = np.asarray(ids, np.int64)
    rvalid = p.robot_id[sel] >= 0
    ovalid = p.obstacle_radius[sel] > 0
    return msgpack.packb({
        "v": SCHEMA_VERSION, "t": "perceptions", "run": run, "tick": tick, "host": host,
        "n": n_robots, "paused": paused, "ids": sel.astype("<i4").tobytes(),
        "vel": np.ascontiguousarray(p.velocity[sel], "<f8").tobytes(),
        "goal": np.ascontiguousarray(p.goal[sel], "<f8").tobytes(),
        "rc": rvalid.sum(axis=1).astype("<i4").tobytes(),
        "rid": p.robot_id[sel][rvalid].astype("<i4").tobytes(),
        "rrel": np.ascontiguousarray(p.robot_rel[sel][rvalid], "<f8").tobytes(),
        "rspin": p.robot_spin[sel][rvalid].astype("i1").tobytes(),
        "oc": ovalid.sum(axis=1).astype("<i4").tobytes(),
        "orel": np.ascontiguousarray(p.obstacle_rel[sel][ovalid], "<f8").tobytes(),
        "orad": np.ascontiguousarray(p.obstacle_radius[sel][ovalid], "<f8").tobytes(),
        "flags": np.asarray(flags)[sel].astype("u1").tobytes(),
        "stage": np.asarray(p.stage)[sel].astype("<i4").tobytes(),
        "inbox": [[k, _pack_radio(inboxes[k])] for k in ids if inboxes.get(k)],
    }, use_bin_type=True)


def decode_perceptions_columnar(data: bytes, run: str, host: str):
    """``(tick, columns)`` of a columnar perception bundle for ``run`` and ``host``
    (:class:`PerceptionColumns`: its ``views()`` hold, per robot in ascending id, the
    values of ``read_perception`` on a message of its own, after the same checks). Raises
    ProtocolError when anything is malformed (the whole bundle is then dropped)."""
    m = _unpack(data, "perceptions")
    if _str(m, "run") != run:
        raise ProtocolError("wrong run")
    if _str(m, "host") != host:
        raise ProtocolError("wrong host")
    tick, n, paused = _int(m, "tick"), _int(m, "n", 1, MAX_ID), m.get("paused")
    if not isinstance(paused, bool):
        raise ProtocolError("bad paused")
    ids = _arr(m, "ids", "<i4", max_count=MAX_ROBOTS)
    k = ids.size
    if k and (ids[0] < 0 or ids[-1] >= n or (k > 1 and (np.diff(ids) <= 0).any())):
        raise ProtocolError("bad ids")
    vel = _arr(m, "vel", "<f8", max_count=3 * MAX_ROBOTS, finite=False)
    dim = vel.size // k if k else 2
    if dim not in (2, 3) or vel.size != k * dim:
        raise ProtocolError("bad vel size")
    goal = _arr(m, "goal", "<f8", k * dim, finite=False)
    rc, oc = _arr(m, "rc", "<i4", k), _arr(m, "oc", "<i4", k)
    if k and (rc.min() < 0 or oc.min() < 0 or rc.max() > MAX_NEIGHBOURS):
        raise ProtocolError("bad counts")
    nr, no = int(rc.sum()), int(oc.sum())
    big = MAX_ROBOTS * MAX_NEIGHBOURS
    rid = _arr(m, "rid", "<i4", nr, max_count=big)
    rrel = _arr(m, "rrel", "<f8", nr * dim, max_count=big * 3, finite=False)
    rspin = _arr(m, "rspin", "i1", nr, max_count=big)
    orad = _arr(m, "orad", "<f8", no, max_count=big, finite=False)
    orel = _arr(m, "orel", "<f8", no * dim, max_count=big * 3, finite=False)
    ones = np.ones(k, np.int64)
    for key, values, per in (("vel", vel, ones * dim), ("goal", goal, ones * dim),
                             ("rrel", rrel, rc * dim), ("orel", orel, oc * dim),
                             ("orad", orad, oc)):
        _finite_rows(key, values, per)
    flags, stage = _arr(m, "flags", "u1", k), _arr(m, "stage", "<i4", k)
    rstart = np.concatenate([[0], np.cumsum(rc)])
    if nr and (rid.min() < 0 or rid.max() >= n):
        raise ProtocolError("bad rid")
    if nr > 1:  # ascending within each robot's list (a new list may start lower)
        first = np.zeros(nr, bool)
        first[rstart[:-1][rc > 0]] = True
        if ((np.diff(rid) <= 0) & ~first[1:]).any():
            raise ProtocolError("bad rid")
    if no and orad.min() <= 0.0:
        raise ProtocolError("bad orad")
    if k and (flags.max() > 15 or stage.min() < 0 or stage.max() > 1000):
        raise ProtocolError("bad flags or stage")
    inbox = _inboxes(m, set(ids.tolist()), n)
    return tick, PerceptionColumns(run, tick, n, dim, paused, ids, vel.reshape(k, dim),
                                   goal.reshape(k, dim), rc, oc, rid, rrel.reshape(nr, dim),
                                   rspin, orel.reshape(no, dim), orad, flags, stage, inbox)


def _finite_rows(key: str, values: np.ndarray, per: np.ndarray) -> None:
    """The per-robot codec's finiteness rule, robot by robot: every value finite and the
    sum of each robot's values finite (``codec._finite`` sums one message's field from
    left to right; here a robot's slice is summed by numpy, which can round an
    overflowing sum differently only for values within a factor of the slice's length
    of the largest float)."""
    if not values.size:
        return
    if not np.isfinite(values).all():
        raise ProtocolError(f"non-finite {key}")
    starts = np.concatenate([[0], np.cumsum(per)[:-1]])[per > 0]
    with np.errstate(over="ignore", invalid="ignore"):
        if not np.isfinite(np.add.reduceat(values, starts)).all():
            raise ProtocolError(f"non-finite {key}")


def _inboxes(m: dict, ids: set, n: int) -> dict:
    boxes = m.get("inbox")
    if not isinstance(boxes, list) or len(boxes) > len(ids):
        raise ProtocolError("bad inbox")
    out: dict[int, list] = {}
    for entry in boxes:
        if (not isinstance(entry, list) or len(entry) != 2 or type(entry[0]) is not int
                or entry[0] not in ids or entry[0] in out):
            raise ProtocolError("bad inbox entry")
        out[entry[0]] = _radio_list({"i": entry[1]}, "i", n, sent=False, limit=MAX_INBOX)
    return out


@dataclass
class PerceptionColumns:
    """A validated columnar perception bundle of K robots: ids ``(K,)``, vel and goal
    ``(K, D)``, neighbour and obstacle counts rc, oc ``(K,)``, the neighbours' rid
    ``(R,)``, rrel ``(R, D)``, rspin ``(R,)`` and the obstacles' orel ``(O, D)``, orad
    ``(O,)`` one robot after another; flags, stage ``(K,)``; inbox: id -> radio list."""

    run: str
    tick: int
    n_robots: int
    dim: int
    paused: bool
    ids: np.ndarray
    vel: np.ndarray
    goal: np.ndarray
    rc: np.ndarray
    oc: np.ndarray
    rid: np.ndarray
    rrel: np.ndarray
    rspin: np.ndarray
    orel: np.ndarray
    orad: np.ndarray
    flags: np.ndarray
    stage: np.ndarray
    inbox: dict

    def views(self) -> list[PerceptionView]:
        """One ``PerceptionView`` per robot: what ``read_perception`` gives for a message
        of its own."""
        dim = self.dim
        vel_l, goal_l = self.vel.ravel().tolist(), self.goal.ravel().tolist()
        rid_l, rrel_l, rspin_l = self.rid.tolist(), self.rrel.ravel().tolist(), \
            self.rspin.tolist()
        orel_l, orad_l = self.orel.ravel().tolist(), self.orad.tolist()
        rc_l, oc_l = self.rc.tolist(), self.oc.tolist()
        fl_l, st_l = self.flags.tolist(), self.stage.tolist()
        views, r0, o0 = [], 0, 0
        for i, k in enumerate(self.ids.tolist()):
            r1, o1 = r0 + rc_l[i], o0 + oc_l[i]
            views.append(PerceptionView(
                run=self.run, tick=self.tick, id=k, n_robots=self.n_robots, dim=dim,
                vel=vel_l[i * dim:(i + 1) * dim], goal=goal_l[i * dim:(i + 1) * dim],
                robot_id=rid_l[r0:r1], robot_rel=rrel_l[r0 * dim:r1 * dim],
                robot_spin=rspin_l[r0:r1], obstacle_rel=orel_l[o0 * dim:o1 * dim],
                obstacle_radius=orad_l[o0:o1], flags=fl_l[i], stage=st_l[i],
                inbox=self.inbox.get(k, []), paused=self.paused))
            r0, o0 = r1, o1
        return views

    def padded(self, rows: np.ndarray) -> Perception:
        """The robots at positions ``rows`` of this bundle as one batch ``Perception``
        (neighbour and obstacle lists padded with -1 / 0 to the longest), what
        ``agents.mind.control`` takes for several robots at once."""
        def pad(counts, width_of, values, fill, dtype):
            start = np.concatenate([[0], np.cumsum(counts)])[:-1][rows]
            c = counts[rows]
            width = int(c.max()) if c.size else 0
            slot = np.arange(width)
            mask = slot[None, :] < c[:, None]
            src = (start[:, None] + slot[None, :])[mask]
            out = np.full((len(rows), width) + width_of, fill, dtype)
            out[mask] = values[src]
            return out

        d = self.dim
        flags = self.flags[rows].astype(np.int64)
        return Perception(
            velocity=self.vel[rows], goal=self.goal[rows],
            robot_rel=pad(self.rc, (d,), self.rrel, 0.0, np.float64),
            robot_id=pad(self.rc, (), self.rid, -1, np.int64),
            robot_spin=pad(self.rc, (), self.rspin, 0, np.int8),
            obstacle_rel=pad(self.oc, (d,), self.orel, 0.0, np.float64),
            obstacle_radius=pad(self.oc, (), self.orad, 0.0, np.float64),
            hit=(flags & FLAG_HIT) != 0, damaged=(flags & FLAG_DAMAGED) != 0,
            at_goal=(flags & FLAG_AT_GOAL) != 0, stage=self.stage[rows].astype(np.int64),
            active=(flags & FLAG_ACTIVE) != 0)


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


@dataclass(frozen=True)
class ActionColumns:
    """The valid rows of one host's action bundle for ``tick``: ids ``(K,)`` int64
    ascending; cmd ``(K, D)`` float64 (units/tick); w, mu ``(K,)`` float64; rv ``(K,)``
    int64; stuck ``(K,)`` bool; outboxes: id -> radio messages (robots that sent any)."""

    tick: int
    ids: np.ndarray
    cmd: np.ndarray
    w: np.ndarray
    mu: np.ndarray
    rv: np.ndarray
    stuck: np.ndarray
    outboxes: dict

    def messages(self, run: str) -> list:
        """The rows as ``ActionMsg``, one per robot (Python values, as decoded alone)."""
        ids, cmd = self.ids.tolist(), self.cmd.tolist()
        w, mu, rv, st = self.w.tolist(), self.mu.tolist(), self.rv.tolist(), self.stuck.tolist()
        return [ActionMsg(run, self.tick, k, cmd[i], outbox=self.outboxes.get(k, []),
                          worthiness=w[i], mutation_rate=mu[i], rules_version=rv[i],
                          stuck=bool(st[i]))
                for i, k in enumerate(ids)]


def decode_action_columns(data: bytes, run: str, host: str, n_robots: int, dim: int,
                          vmax: float) -> tuple[ActionColumns, list[tuple[int, str]]]:
    """``(columns, refused)`` of a columnar bundle: the valid rows as
    :class:`ActionColumns`, and ``(id, reason)`` per row refused by the per-robot rules
    of ``ActionMsg.decode`` (finite command within vmax, worthiness, mutation rate,
    rules version, outbox). ProtocolError if the envelope is malformed (the whole
    bundle is then dropped)."""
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
    ids_l = ids.tolist()
    keep = np.ones(k, bool)
    keep[list(bad)] = False
    cols = ActionColumns(tick=tick, ids=ids[keep].astype(np.int64), cmd=cmd[keep],
                         w=w[keep], mu=mu[keep], rv=rv[keep], stuck=stuck[keep] != 0,
                         outboxes={i: b for i, b in outboxes.items() if keep[row[i]]})
    return cols, [(ids_l[i], why) for i, why in sorted(bad.items())]


def decode_actions(data: bytes, run: str, host: str, n_robots: int, dim: int,
                   vmax: float) -> tuple[list, list[tuple[int, str]]]:
    """:func:`decode_action_columns` with the valid rows as ``ActionMsg`` (one robot's
    message each, as ``ActionMsg.decode`` gives it)."""
    cols, refused = decode_action_columns(data, run, host, n_robots, dim, vmax)
    return cols.messages(run), refused
