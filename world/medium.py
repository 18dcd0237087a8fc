"""The medium: who perceives whom, and whose messages reach whom (SPEC §2).

One pure, vectorized definition used for sensing and for radio:
- a robot perceives another robot within range ``rng`` (distance <= rng) unless the
  line of sight is obstructed: some obstacle of radius ``r`` has ``minD < r``, with
  ``minD`` the distance from its centre to the segment between the two robots
  (standard point-segment distance, parameter clamped to [0, 1]); grazing
  (``minD == r``) stays visible;
- a robot senses an obstacle whose centre is within ``radius + margin``;
- the goal is perceived at any distance.

Walls (2D) follow the same definition: a wall is the capsule of the points within
``half`` (half its thickness) of its axis segment, as an obstacle is the disc of the
points within ``r`` of its centre. It blocks a line of sight when the sight segment
passes strictly closer than ``half`` to its axis (the segment-segment distance; a
zero-length wall is exactly a disc). A robot perceives a wall as an obstacle of radius
``half`` centred at the axis point nearest to it (:func:`wall_points`), so the mind, the
wire format and the obstacle-robot law need nothing new: the distance to that virtual
centre is the distance to the wall's axis.

Visibility is symmetric by construction: the segment is always taken from the robot
with the lower index to the one with the higher index, so rounding cannot make A see
B while B does not see A.

These functions are the specification; ``world.kernel.step`` computes the same sets with
cell lists for large swarms, and a test holds the two equal.
"""

from __future__ import annotations

import numpy as np


def _norm(v: np.ndarray) -> np.ndarray:
    r2 = v[..., 0] * v[..., 0]
    for k in range(1, v.shape[-1]):
        r2 = r2 + v[..., k] * v[..., k]
    return np.sqrt(r2)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    s = a[..., 0] * b[..., 0]
    for k in range(1, a.shape[-1]):
        s = s + a[..., k] * b[..., k]
    return s


def nearest_on_segment(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The point of segment ``ab`` nearest to each point ``c``: ``(..., D)``, broadcast.

    ``a + q (b - a)`` with ``q = clamp(((c - a) . (b - a)) / |b - a|^2, 0, 1)``; a
    degenerate segment (a == b) gives ``a``.
    """
    ab = b - a
    den = _dot(ab, ab)
    num = _dot(c - a, ab)
    q = np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), 0.0)
    q = np.minimum(np.maximum(q, 0.0), 1.0)
    return a + q[..., None] * ab


def segment_distance(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance from points ``c`` to segments ``ab``; arrays ``(..., D)`` broadcast."""
    return _norm(nearest_on_segment(a, b, c) - c)


def _side(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.sign(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0])


def wall_blocks(p: np.ndarray, q: np.ndarray, wa: np.ndarray, wb: np.ndarray,
                half: np.ndarray) -> np.ndarray:
    """True where the wall ``(wa, wb, half)`` blocks the sight segment ``pq`` (2D).

    p, q, wa, wb: ``(..., 2)`` broadcast; half: ``(...)`` half thickness. Blocked when
    the two segments cross, or when the nearest of the four endpoint-to-segment
    distances (their distance when they do not cross) is below ``half``.
    """
    cross = ((_side(wb - wa, p - wa) * _side(wb - wa, q - wa) < 0)
             & (_side(q - p, wa - p) * _side(q - p, wb - p) < 0))
    d = np.minimum(np.minimum(segment_distance(wa, wb, p), segment_distance(wa, wb, q)),
                   np.minimum(segment_distance(p, q, wa), segment_distance(p, q, wb)))
    return cross | (d < half)


def wall_points(pos: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """Each robot's nearest point of each wall axis: ``(..., N, W, 2)``.

    pos: ``(..., N, 2)``; walls: ``(..., W, 4)`` rows ``ax, ay, bx, by``.
    """
    a = walls[..., None, :, 0:2]
    b = walls[..., None, :, 2:4]
    return nearest_on_segment(a, b, pos[..., :, None, :])


def line_of_sight(a: np.ndarray, b: np.ndarray, centres: np.ndarray, radii: np.ndarray,
                  walls: np.ndarray | None = None, half: np.ndarray | None = None):
    """True where no obstacle and no wall blocks segment ``ab``.

    a, b: ``(..., D)``; centres: ``(..., M, D)``; radii: ``(..., M)`` (a radius of 0 never
    blocks); walls: ``(..., W, 4)`` with half thicknesses ``(..., W)`` (2D). Returns
    ``(...)`` bool.
    """
    clear = np.ones(np.broadcast_shapes(a.shape[:-1], b.shape[:-1]), bool)
    if centres.shape[-2] > 0:
        d = segment_distance(a[..., None, :], b[..., None, :], centres)
        clear = clear & ~np.any(d < radii, axis=-1)
    if walls is not None and walls.shape[-2] > 0:
        hit = wall_blocks(a[..., None, :], b[..., None, :], walls[..., 0:2], walls[..., 2:4],
                          half)
        clear = clear & ~np.any(hit, axis=-1)
    return clear


def robot_visibility(
    pos: np.ndarray,
    rng: float,
    obstacles: np.ndarray | None = None,
    radii: np.ndarray | None = None,
    occlusion: bool = False,
    walls: np.ndarray | None = None,
    wall_half: np.ndarray | None = None,
) -> np.ndarray:
    """Who perceives whom: ``(B, N, N)`` bool, symmetric, False on the diagonal.

    pos: ``(B, N, D)`` robot positions; rng: range in units; obstacles: ``(B, M, D)``;
    radii: ``(B, M)``; occlusion: apply obstructed perception (by obstacles and walls);
    walls: ``(B, W, 4)``, wall_half ``(B, W)`` (2D only).
    """
    pos = np.asarray(pos, dtype=np.float64)
    b, n, _ = pos.shape
    rel = pos[:, None, :, :] - pos[:, :, None, :]  # rel[b, i, j] = pos[j] - pos[i]
    vis = _norm(rel) <= rng
    idx = np.arange(n)
    vis[:, idx, idx] = False
    # Symmetrize through the lower-index robot: range is computed from i's side for
    # i < j and mirrored, so |pos_j - pos_i| rounding cannot break symmetry.
    upper = np.triu(np.ones((n, n), bool), 1)
    vis = np.where(upper, vis, np.swapaxes(vis, 1, 2))
    vis[:, idx, idx] = False
    has_obs = obstacles is not None and obstacles.shape[1] > 0
    has_walls = walls is not None and walls.shape[1] > 0
    if occlusion and (has_obs or has_walls):
        # only pairs in range (in some environment) can be blocked
        ii, jj = np.nonzero(upper & vis.any(axis=0))
        a = pos[:, ii, :]  # (B, P, D) lower-index end
        bb = pos[:, jj, :]
        cen = obstacles[:, None, :, :] if has_obs else np.zeros((b, 1, 0, pos.shape[2]))
        rad = radii[:, None, :] if has_obs else np.zeros((b, 1, 0))
        clear = line_of_sight(a, bb, cen, rad, walls[:, None] if has_walls else None,
                              wall_half[:, None] if has_walls else None)  # (B, P)
        block = np.zeros((b, n, n), bool)
        block[:, ii, jj] = ~clear
        block[:, jj, ii] = ~clear
        vis &= ~block
    return vis


def sensed(pos: np.ndarray, centres: np.ndarray, radii: np.ndarray, margin: float):
    """Which of its own obstacle list each robot senses: ``(..., N, K)`` bool.

    pos: ``(..., N, D)``; centres: ``(..., N, K, D)`` per robot (obstacles, then the
    :func:`wall_points`); radii ``(..., K)``; sensed within radius + margin.
    """
    return _norm(centres - pos[..., :, None, :]) <= (radii[..., None, :] + margin)


def obstacle_visibility(
    pos: np.ndarray, obstacles: np.ndarray, radii: np.ndarray, margin: float
) -> np.ndarray:
    """Which obstacles each robot senses: ``(B, N, M)`` bool.

    pos: ``(B, N, D)``; obstacles: ``(B, M, D)``; radii: ``(B, M)``; an obstacle is sensed
    when the distance to its centre is <= radius + margin.
    """
    rel = obstacles[:, None, :, :] - pos[:, :, None, :]
    return _norm(rel) <= (radii[:, None, :] + margin)


def deliveries(visible: np.ndarray, sender: np.ndarray, receiver: np.ndarray) -> np.ndarray:
    """Which messages the medium delivers: ``visible[b, receiver, sender]``.

    visible: ``(B, N, N)`` from :func:`robot_visibility` at the radio range; sender,
    receiver: ``(B, P)`` robot indices (-1 = none). Returns ``(B, P)`` bool.
    """
    b = np.arange(visible.shape[0])[:, None]
    ok = (sender >= 0) & (receiver >= 0)
    s = np.where(ok, sender, 0)
    r = np.where(ok, receiver, 0)
    return ok & visible[b, r, s]


def lists_of(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row-wise indices of the True entries of ``mask (N, M)``, ascending, padded with
    -1: ``(ids (N, K), counts (N,))``, K the largest count."""
    counts = mask.sum(axis=1)
    k = int(counts.max()) if len(counts) else 0
    out = np.full((mask.shape[0], k), -1, np.int64)
    rows, cols = np.nonzero(mask)
    slot = np.arange(len(rows)) - np.repeat(np.cumsum(counts) - counts, counts)
    out[rows, slot] = cols
    return out, counts


def route(outboxes: dict[int, list[dict]], visible) -> dict[int, list[dict]]:
    """Deliver radio messages through the medium: ``{receiver: [messages]}``.

    outboxes: ``{sender: [message maps with "to" (-1 = broadcast)]}``; visible:
    ``(N, N)`` bool at the radio range (``visible[receiver, sender]``), or the same as
    lists ``(ids (N, K), counts (N,))`` (:func:`lists_of`; visibility is mutual, so a
    sender's row names its receivers). The world stamps
    ``"from"`` (a sender cannot claim another id). Each receiver's inbox is ordered by
    sender id, then by the sender's outbox order; a message to a robot out of range or
    out of sight is lost, as on a real radio.
    """
    if isinstance(visible, tuple):
        ids, counts = visible
        hears = {s: ids[s, :counts[s]].tolist() for s in outboxes if 0 <= s < len(counts)}
    else:
        hears = {s: np.nonzero(visible[:, s])[0].tolist() for s in outboxes}
    inbox: dict[int, list[dict]] = {}
    for sender in sorted(outboxes):
        for msg in outboxes[sender]:
            to = msg["to"]
            stamped = dict(msg)
            stamped["from"] = sender
            if to < 0:
                for receiver in hears.get(sender, []):
                    inbox.setdefault(receiver, []).append(stamped)
            elif to in hears.get(sender, ()):
                inbox.setdefault(to, []).append(stamped)
    return inbox
