"""The learner's radio traffic as edge lists, and its two transports.

The learner never sees message maps: it reads an :data:`Inbox` and writes an
:data:`Outbox`, both ``{kind: {field: array}}`` with one row per message:

- outbox rows carry ``send`` (index of the sending robot in the mind state) and ``to``
  (target robot id, -1 = broadcast);
- inbox rows carry ``recv`` (index of the receiving robot in the mind state) and
  ``from`` (sender robot id, stamped by the medium).

Two transports deliver them, with the same semantics (the medium's range and line of
sight, one tick of latency):

- an agent process turns its outbox into the message maps of ``ActionMsg.outbox``
  (:func:`outbox_to_messages`); the world routes them with ``world.medium.route`` and
  the next perception's inbox is turned back into edges (:func:`inbox_from_messages`);
- the batch engine routes a stacked outbox of B environments in memory
  (:func:`route_stacked`) with the same visibility matrices.

Learner decisions never depend on the order of rows (ties break by sender id), so both
transports give the same result.
"""

from __future__ import annotations

import numpy as np

WHAT = {"or": 1, "rr": 2, "gr": 3}
WHAT_NAME = {v: k for k, v in WHAT.items()}

# kind -> ((field, dtype), ...); "g" rows are whole genomes (G,)
FIELDS = {
    "beacon": (("w", np.float64), ("mu", np.float64), ("mv", np.bool_), ("rv", np.int64)),
    "req": (("what", np.int64),),
    "rules": (("what", np.int64), ("g", np.float64), ("mu", np.float64), ("w", np.float64),
              ("rv", np.int64)),
    "warn": (("mu", np.float64),),
    "credit": (("amt", np.float64), ("rv", np.int64)),
}


def _empty_kind(kind: str, ends: tuple[str, str], genes: int) -> dict:
    out = {ends[0]: np.zeros(0, np.int64), ends[1]: np.zeros(0, np.int64)}
    for name, dt in FIELDS[kind]:
        out[name] = np.zeros((0, genes) if name == "g" else 0, dt)
    return out


def empty_inbox(genes: int) -> dict:
    return {k: _empty_kind(k, ("recv", "from"), genes) for k in FIELDS}


def empty_outbox(genes: int) -> dict:
    return {k: _empty_kind(k, ("send", "to"), genes) for k in FIELDS}


def outbox_rows(kind: str, send, to, genes: int, **fields) -> dict:
    """One kind's rows (arrays of equal length)."""
    out = {"send": np.asarray(send, np.int64).reshape(-1),
           "to": np.broadcast_to(np.asarray(to, np.int64), np.shape(send)).reshape(-1).copy()}
    for name, dt in FIELDS[kind]:
        v = np.asarray(fields[name], dt)
        out[name] = v.reshape(-1, genes) if name == "g" else np.broadcast_to(
            v, out["send"].shape).copy()
    return out


# ------------------------------------------------------------------ agent transport
def outbox_to_messages(outbox: dict | None, ids: np.ndarray | None = None) -> list[dict]:
    """Message maps for ``ActionMsg.outbox`` (an agent process: one robot)."""
    if outbox is None:
        return []
    msgs = []
    for kind, rows in outbox.items():
        for r in range(len(rows["send"])):
            m = {"k": kind, "to": int(rows["to"][r])}
            for name, _dt in FIELDS[kind]:
                v = rows[name][r]
                if name == "what":
                    m[name] = WHAT_NAME[int(v)]
                elif name == "g":
                    m[name] = np.asarray(v, np.float64).copy()
                elif name == "mv":
                    m[name] = bool(v)
                elif name == "rv":
                    m[name] = int(v)
                else:
                    m[name] = float(v)
            msgs.append(m)
    return msgs


def inbox_from_messages(msgs: list[dict] | None, genes: int, recv: int = 0) -> dict:
    """Edges from the validated message maps of a perception's inbox (one robot)."""
    inbox = empty_inbox(genes)
    if not msgs:
        return inbox
    by_kind: dict[str, list[dict]] = {}
    for m in msgs:
        if m["k"] == "rules" and np.asarray(m["g"]).size != genes:
            continue  # a genome of another law cannot be used; dropped like noise
        by_kind.setdefault(m["k"], []).append(m)
    for kind, items in by_kind.items():
        rows = {"recv": np.full(len(items), recv, np.int64),
                "from": np.array([m["from"] for m in items], np.int64)}
        for name, dt in FIELDS[kind]:
            if name == "what":
                rows[name] = np.array([WHAT[m[name]] if m[name] in WHAT else 0 for m in items],
                                      np.int64)
            elif name == "g":
                rows[name] = np.stack([np.asarray(m[name], np.float64) for m in items])
            else:
                rows[name] = np.array([m[name] for m in items], dt)
        inbox[kind] = rows
    return inbox


# ------------------------------------------------------------------ batch transport
def route_stacked(outbox: dict, visible: np.ndarray) -> dict:
    """Deliver a stacked outbox of B environments x N robots through the medium.

    outbox rows: ``send`` = b * N + i, ``to`` = target id within the environment or -1;
    visible: ``(B, N, N)`` bool, ``visible[b, receiver, sender]`` at the radio range.
    Returns the inbox with ``recv`` = b * N + receiver and ``from`` = sender id.
    """
    n = visible.shape[1]
    inbox = {}
    for kind, rows in outbox.items():
        send = rows["send"]
        if send.size == 0:
            none = np.zeros(0, np.int64)
            inbox[kind] = {"recv": none, "from": none,
                           **{name: rows[name][:0] for name, _dt in FIELDS[kind]}}
            continue
        env, sender = send // n, send % n
        to = rows["to"]
        bc = to < 0
        # broadcasts: every robot that sees the sender
        m_idx, receiver = np.nonzero(visible[env[bc], :, sender[bc]])
        src = np.nonzero(bc)[0][m_idx]
        # targeted: only if the target sees the sender
        tg = np.nonzero(~bc)[0]
        ok = visible[env[tg], to[tg], sender[tg]]
        src = np.concatenate([src, tg[ok]])
        recv_local = np.concatenate([receiver, to[tg][ok]])
        out = {"recv": env[src] * n + recv_local, "from": sender[src]}
        for name, _dt in FIELDS[kind]:
            out[name] = rows[name][src]
        inbox[kind] = out
    return inbox
