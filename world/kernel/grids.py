"""Uniform grids for the batch kernel: counting-sort bins, the obstacle grids, and the
small helpers the kernel shares (sorting a few ids, union-find, one-genome test).

Items within a cell keep ascending index order, so scanning cells and sorting the few
candidates gives the kernel the ascending order it sums in.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

MAX_CELLS_PER_AXIS = 2048


@nb.njit(cache=True, error_model="numpy")
def build_grid(pts, n, cell, x0, y0, nx, ny, start, items):
    """Counting sort of ``pts[:n]`` (x, y) into cells; ``start`` has nx*ny + 1 slots.

    Items within a cell keep ascending index order. Returns nothing; fills start/items.
    """
    ncell = nx * ny
    for c in range(ncell + 1):
        start[c] = 0
    for i in range(n):
        cx = min(max(int((pts[i, 0] - x0) / cell), 0), nx - 1)
        cy = min(max(int((pts[i, 1] - y0) / cell), 0), ny - 1)
        start[cy * nx + cx + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    fill = start[:ncell].copy()
    for i in range(n):
        cx = min(max(int((pts[i, 0] - x0) / cell), 0), nx - 1)
        cy = min(max(int((pts[i, 1] - y0) / cell), 0), ny - 1)
        c = cy * nx + cx
        items[fill[c]] = i
        fill[c] += 1


@nb.njit(cache=True, error_model="numpy")
def grid_shape(pts, n, cell):
    """(x0, y0, cell, nx, ny) covering ``pts[:n]``; cells grow if the box is huge."""
    x0 = pts[0, 0]
    x1 = x0
    y0 = pts[0, 1]
    y1 = y0
    for i in range(1, n):
        x0 = min(x0, pts[i, 0])
        x1 = max(x1, pts[i, 0])
        y0 = min(y0, pts[i, 1])
        y1 = max(y1, pts[i, 1])
    span = max(x1 - x0, y1 - y0)
    cell = max(cell, span / (MAX_CELLS_PER_AXIS - 1))
    nx = int((x1 - x0) / cell) + 1
    ny = int((y1 - y0) / cell) + 1
    return x0, y0, cell, nx, ny


@nb.njit(cache=True, error_model="numpy")
def _sort_by_id(buf, rbuf, n):
    """Insertion sort of ``buf[:n]`` (ids), carrying ``rbuf[:n]`` along (the pairs'
    squared distances; a scratch row where nothing rides along)."""
    for a in range(1, n):
        v = buf[a]
        r = rbuf[a]
        b = a - 1
        while b >= 0 and buf[b] > v:
            buf[b + 1] = buf[b]
            rbuf[b + 1] = rbuf[b]
            b -= 1
        buf[b + 1] = v
        rbuf[b + 1] = r


@nb.njit(cache=True, error_model="numpy")
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def same_rules(genomes: np.ndarray) -> np.ndarray:
    """``(B,)`` bool: whether every robot of an environment carries the same genome
    (``genomes (B, N, G)``; a NaN allele is unequal to itself), computed once when the
    rules change rather than in every step."""
    if genomes.shape[1] == 0:
        return np.ones(genomes.shape[0], bool)
    return (genomes == genomes[:, :1]).all(axis=(1, 2))


def obstacle_grids(obs: np.ndarray, rad: np.ndarray, cell: float, occlusion_reach: float):
    """Static obstacle grids for B environments.

    obs: ``(B, M, D)``; rad: ``(B, M)``; cell: >= the reach of sensing and collisions
    (``max radius + margin``), so they scan 3 x 3 cells; occlusion_reach: sensor range +
    max radius, scanned as ``ceil(reach / cell)`` cells around a robot.
    Returns ``(cells (B, C+1) int64, items (B, M) int64, meta (B, 7) float64)`` with meta
    ``[x0, y0, cell, nx, ny, occlusion_scan, max radius]``; C is the largest cell count.
    """
    b, m = rad.shape
    metas, starts, items = [], [], np.zeros((b, max(m, 1)), np.int64)
    for e in range(b):
        if m == 0:
            metas.append((0.0, 0.0, cell, 1, 1, 1, 0.0))
            starts.append(np.zeros(2, np.int64))
            continue
        x0, y0, c, nx, ny = grid_shape(obs[e], m, cell)
        start = np.empty(nx * ny + 1, np.int64)
        build_grid(obs[e], m, c, x0, y0, nx, ny, start, items[e])
        metas.append((x0, y0, c, nx, ny, max(1, int(np.ceil(occlusion_reach / c))),
                      float(rad[e].max())))
        starts.append(start)
    width = max(len(s) for s in starts)
    cells = np.zeros((b, width), np.int64)
    for e, s in enumerate(starts):
        cells[e, : len(s)] = s
        cells[e, len(s):] = s[-1]
    return cells, items, np.array(metas, dtype=np.float64)


@nb.njit(cache=True, error_model="numpy")
def _hoods(start, items, nx, ny, hstart, hitems):
    """Each cell's 3 x 3 neighbourhood: the items of the cells around it (itself
    included), ascending, ``hitems[hstart[c]:hstart[c + 1]]``."""
    k = 0
    scratch = np.empty(hitems.shape[0])  # the sort carries nothing here
    for cy in range(ny):
        for cx in range(nx):
            hstart[cy * nx + cx] = k
            first = k
            for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
                for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
                    g = gy * nx + gx
                    for s in range(start[g], start[g + 1]):
                        hitems[k] = items[s]
                        k += 1
            _sort_by_id(hitems[first:k], scratch[first:k], k - first)
    hstart[nx * ny] = k


def obstacle_hoods(cells: np.ndarray, items: np.ndarray, meta: np.ndarray):
    """The 3 x 3 neighbourhoods of the static obstacle grids of :func:`obstacle_grids`:
    ``(hcells (B, C+1) int64, hitems (B, 9M) int64)``; cell ``c`` of environment ``e``
    (``meta`` x0, y0, cell, nx, ny) senses and hits, ascending, the obstacles
    ``hitems[e, hcells[e, c]:hcells[e, c + 1]]``: a robot reads one slice, not nine
    cells and a sort."""
    b = cells.shape[0]
    hcells = np.zeros(cells.shape, np.int64)
    hitems = np.zeros((b, max(9 * items.shape[1], 1)), np.int64)
    for e in range(b):
        nx, ny = int(meta[e, 3]), int(meta[e, 4])
        _hoods(cells[e], items[e], nx, ny, hcells[e], hitems[e])
        hcells[e, nx * ny + 1:] = hcells[e, nx * ny]
    return hcells, hitems


@nb.njit(cache=True, error_model="numpy")
def connectivity(pos, active, rng):
    """``(neighbour counts (N,) int32, largest connected component)`` of one environment,
    equal to ``world.metrics_core.connectivity_stats`` (same distance arithmetic) in
    O(N k) through a uniform grid of cell ``rng`` instead of an N x N matrix.

    pos ``(N, D)`` (the grid bins x, y; z only enters the distance); active ``(N,)``.
    """
    n, dim = pos.shape
    counts = np.zeros(n, np.int32)
    if n == 0:
        return counts, 0
    x0, y0, cell, nx, ny = grid_shape(pos, n, rng)
    start = np.empty(nx * ny + 1, np.int64)
    items = np.empty(n, np.int64)
    build_grid(pos, n, cell, x0, y0, nx, ny, start, items)
    parent = np.arange(n)
    far2 = rng * rng * (1.0 + 1e-9)  # beyond it, sqrt(r2) > rng for sure: no sqrt
    for i in range(n):
        if not active[i]:
            continue
        cx = min(max(int((pos[i, 0] - x0) / cell), 0), nx - 1)
        cy = min(max(int((pos[i, 1] - y0) / cell), 0), ny - 1)
        for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
            for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
                c = gy * nx + gx
                for t in range(start[c], start[c + 1]):
                    j = items[t]
                    # each pair once, from its lower id, for both sides: the squared
                    # offsets are the same either way round (negation is exact)
                    if j <= i or not active[j]:
                        continue
                    r2 = 0.0
                    for k in range(dim):
                        e = pos[j, k] - pos[i, k]
                        r2 = e * e if k == 0 else r2 + e * e
                    if r2 <= far2 and math.sqrt(r2) <= rng:
                        counts[i] += 1
                        counts[j] += 1
                        link(parent, i, j)
    return counts, largest_component(parent, active, n)


@nb.njit(cache=True, inline="always", error_model="numpy")
def link(parent, i, j):
    """Join robots ``i`` and ``j`` in the union-find ``parent`` (the lower root wins)."""
    ri = _find(parent, i)
    rj = _find(parent, j)
    if ri != rj:
        parent[max(ri, rj)] = min(ri, rj)


@nb.njit(cache=True, inline="always", error_model="numpy")
def largest_component(parent, active, n):
    """The largest connected component among the active robots ``(N,)`` (union-find
    ``parent``)."""
    sizes = np.zeros(n, np.int64)
    best = 0
    for i in range(n):
        if active[i]:
            root = _find(parent, i)
            sizes[root] += 1
            if sizes[root] > best:
                best = sizes[root]
    return best
