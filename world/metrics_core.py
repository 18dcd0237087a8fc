"""Graph primitives of the metrics (SPEC §3), the reference twins of the kernel's.

Two robots are connected when their separation is <= 1.5 R (distance only, no line of
sight: the thesis' definition). Only active robots count.
"""

from __future__ import annotations

import numpy as np

from agents.mind import norm


def connectivity_stats(pos: np.ndarray, active: np.ndarray, rng: float):
    """``(neighbour counts (N,), size of the largest connected component)``.

    pos: ``(N, D)``; active: ``(N,)`` bool; rng: connection range in units.
    """
    n = len(pos)
    rel = pos[None, :, :] - pos[:, None, :]
    adj = (norm(rel) <= rng) & active[:, None] & active[None, :]
    adj[np.arange(n), np.arange(n)] = False
    counts = adj.sum(axis=1).astype(np.int32)
    label = np.where(active, np.arange(n), -1)
    # Min-label propagation until stable: small graphs, exact, no recursion.
    for _ in range(n):
        nbr_min = np.where(adj, label[None, :], n).min(axis=1, initial=n)
        new = np.where(active, np.minimum(label, nbr_min), -1)
        if np.array_equal(new, label):
            break
        label = new
    if not active.any():
        return counts, 0
    return counts, int(np.bincount(label[active]).max())
