"""One tick's actions as columns: what the world took, from whom, and who it still waits for.

A robot's action arrives on its own key (one message, taken by :meth:`ActionTable.take`)
or in its host's bundle (a block of rows, :meth:`ActionTable.take_rows`): both write
the same arrays, so the world integrates from arrays and never walks the robots in
Python (at 10,000 robots a per-robot intake was a third of the world's serial part).
The rules of which action counts are the world's (``world.traffic``); this table holds
the state they read and write.
"""

from __future__ import annotations

from collections import deque

import numpy as np

# Latency rows kept: at most this many float32 values in all (a few MB), and at most
# HISTORY_TICKS ticks.
HISTORY_VALUES = 2_000_000
HISTORY_TICKS = 1000


class ActionTable:
    """The actions of the tick in progress, for ``n`` robots in ``dim`` dimensions.

    ``got (N,)``: an action was taken this tick; ``cmd (N, D)`` units/tick, ``w``,
    ``mu`` float64, ``rv`` int64, ``stuck`` bool ``(N,)``: its values (rows without an
    action are zero); ``outboxes``: id -> radio messages; ``waiting (N,)``: robots the
    tick still waits for (``n_waiting`` of them); ``lat (N,)`` float32: seconds from
    the perceptions' publication to the action (NaN: none this tick)."""

    def __init__(self, n: int, dim: int) -> None:
        self.n = n
        self.got = np.zeros(n, bool)
        self.cmd = np.zeros((n, dim))
        self.w = np.zeros(n)
        self.mu = np.zeros(n)
        self.rv = np.zeros(n, np.int64)
        self.stuck = np.zeros(n, bool)
        self.outboxes: dict[int, list] = {}
        self.waiting = np.zeros(n, bool)
        self.n_waiting = 0
        self.lat = np.full(n, np.nan, np.float32)
        self.rows: deque[np.ndarray] = deque(maxlen=max(1, min(HISTORY_TICKS,
                                                               HISTORY_VALUES // max(n, 1))))

    def begin(self, wait_for: np.ndarray) -> None:
        """A new tick: nothing taken yet; wait for robots ``wait_for`` (ids)."""
        if self.got.any():
            self.rows.append(self.lat.copy())
        self.got[:] = False
        self.cmd[:] = 0.0
        self.outboxes = {}
        self.lat[:] = np.nan
        self.waiting[:] = False
        self.waiting[wait_for] = True
        self.n_waiting = int(self.waiting.sum())

    def take(self, k: int, a, latency: float) -> None:
        """Robot ``k``'s action ``a`` (an ``ActionMsg``) is this tick's."""
        self.got[k] = True
        self.cmd[k] = a.command
        self.w[k], self.mu[k], self.rv[k], self.stuck[k] = (
            a.worthiness, a.mutation_rate, a.rules_version, a.stuck)
        if a.outbox:
            self.outboxes[k] = a.outbox
        self.lat[k] = latency

    def take_rows(self, cols, rows: np.ndarray, latency: float) -> None:
        """Rows ``rows`` of a host's ``ActionColumns`` ``cols`` are this tick's."""
        ids = cols.ids[rows]
        self.got[ids] = True
        self.cmd[ids] = cols.cmd[rows]
        self.w[ids], self.mu[ids] = cols.w[rows], cols.mu[rows]
        self.rv[ids], self.stuck[ids] = cols.rv[rows], cols.stuck[rows]
        if cols.outboxes:
            kept = set(ids.tolist())
            self.outboxes.update((k, box) for k, box in cols.outboxes.items() if k in kept)
        self.lat[ids] = latency

    def done_waiting(self, ids) -> bool:
        """Robots ``ids`` (an int or an id array) are no longer waited for; True once the
        tick waits for no one."""
        if isinstance(ids, int):
            if self.waiting[ids]:
                self.waiting[ids] = False
                self.n_waiting -= 1
            return self.n_waiting <= 0
        self.n_waiting -= int(self.waiting[ids].sum())
        self.waiting[ids] = False
        return self.n_waiting <= 0

    def latencies(self) -> np.ndarray:
        """Every latency kept, in seconds (the last ticks, then the tick in progress)."""
        rows = [*self.rows, self.lat]
        flat = np.concatenate(rows)
        return flat[np.isfinite(flat)].astype(np.float64)

    def robot_latencies(self) -> list[np.ndarray]:
        """Per robot, its latencies kept (seconds, oldest first)."""
        m = np.stack([*self.rows, self.lat])
        return [col[np.isfinite(col)].astype(np.float64) for col in m.T]
