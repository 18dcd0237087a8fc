"""A braille minimap of a running swarm: obstacles, goals, robots and their links.

The canvas packs 2 x 4 dots into each character cell (Unicode braille, U+2800 to
U+28FF). A terminal cell is about twice as tall as it is wide, so one dot is about
square and a world box keeps its shape when scaled by the same factor on both axes.
Colour is per cell, not per dot: the last draw that touches a cell sets its style,
which is why the minimap draws obstacles first and robots last.

Only x and y are drawn; a 3D world shows its x-y projection.
"""

from __future__ import annotations

import math

import numpy as np
from rich.text import Text

from observer.view import FLAG_ACTIVE, FLAG_AT_GOAL, FLAG_DAMAGED, FLAG_HIT, Frame, WorldInfo

BRAILLE = 0x2800
# Bit of the dot at [row, column] of a cell: Unicode numbers dots 1-3 down the left
# column and 4-6 down the right one; dots 7 and 8 (the bottom row) came later.
_BIT = np.array([[0x01, 0x08], [0x02, 0x10], [0x04, 0x20], [0x40, 0x80]], np.uint8)

LINK_FACTOR = 1.5  # robots closer than LINK_FACTOR * R are linked on the map
MAX_LINKS = 400  # beyond this, an even sample of the links: big swarms stay fast
_MAX_OFFSETS = 256  # sweep depth bound in link_pairs (all robots at one x)

# Robot states, in drawing order: later ones win a shared cell, so trouble shows.
INACTIVE, ACTIVE, AT_GOAL, STUCK, COLLIDED, DEAD = range(6)
STATE_NAMES = ("inactive", "active", "at goal", "stuck", "collided", "dead")
STATE_STYLES = ("grey58", "green", "bold bright_green", "bold yellow", "bold red", "bold magenta")
# A glyph per state, so the map reads without colour: active robots are braille dots
# (a lattice stays a lattice); every other state takes its robot's whole cell.
STATE_GLYPHS = ("·", None, "◎", "!", "✕", "†")
DOT_GLYPH = "⣿"  # what the legend shows for the dot-drawn state
STYLE_OBSTACLE = "grey35"
STYLE_LINK = "dark_cyan"
STYLE_GOAL = "bold bright_cyan"
STYLE_OTHER_GOAL = "dim cyan"
STYLE_STAGE = "grey23"


class BrailleCanvas:
    """``width_chars`` x ``height_chars`` cells, i.e. ``2 * width`` x ``4 * height`` dots.

    Dot coordinates: x to the right, y downwards, ``(0, 0)`` the top-left dot; fractional
    coordinates are floored. Dots outside the canvas are dropped silently. Each draw
    takes an optional ``style`` (a rich style string) that it sets on every cell it
    touches; ``None`` leaves the cell's style as it is.
    """

    def __init__(self, width_chars: int, height_chars: int):
        self.width, self.height = max(0, int(width_chars)), max(0, int(height_chars))
        self.bits = np.zeros((self.height, self.width), np.uint8)  # (rows, cols)
        self.styles = np.full((self.height, self.width), "", dtype=object)
        self.chars = np.full((self.height, self.width), "", dtype=object)  # whole-cell glyphs

    @property
    def dot_width(self) -> int:
        return 2 * self.width

    @property
    def dot_height(self) -> int:
        return 4 * self.height

    def dots(self, xs, ys, style: str | None = None) -> None:
        """Set the dots ``(xs[i], ys[i])``; arrays of any matching shape."""
        x = np.asarray(xs, np.float64).ravel()
        y = np.asarray(ys, np.float64).ravel()
        ok = np.isfinite(x) & np.isfinite(y)
        x, y = np.floor(x[ok]), np.floor(y[ok])
        ok = (x >= 0) & (x < self.dot_width) & (y >= 0) & (y < self.dot_height)
        ix, iy = x[ok].astype(np.intp), y[ok].astype(np.intp)
        if ix.size == 0:
            return
        cells = (iy // 4, ix // 2)
        np.bitwise_or.at(self.bits, cells, _BIT[iy % 4, ix % 2])
        if style is not None:
            self.styles[cells] = style

    def marks(self, xs, ys, glyph: str, style: str) -> None:
        """Put ``glyph`` in the cells holding the dots ``(xs[i], ys[i])`` (over any dots)."""
        x = np.asarray(xs, np.float64).ravel()
        y = np.asarray(ys, np.float64).ravel()
        ok = np.isfinite(x) & np.isfinite(y)
        x, y = np.floor(x[ok]), np.floor(y[ok])
        ok = (x >= 0) & (x < self.dot_width) & (y >= 0) & (y < self.dot_height)
        cells = (y[ok].astype(np.intp) // 4, x[ok].astype(np.intp) // 2)
        self.chars[cells] = glyph
        self.styles[cells] = style

    def dot(self, x: float, y: float, style: str | None = None) -> None:
        """Set one dot."""
        self.dots([x], [y], style)

    def lines(self, x0, y0, x1, y1, style: str | None = None) -> None:
        """Straight segments ``(x0[i], y0[i]) - (x1[i], y1[i])``, clipped to the canvas."""
        seg = np.stack(np.broadcast_arrays(*(np.asarray(v, np.float64).ravel()
                                             for v in (x0, y0, x1, y1))))
        seg = seg[:, np.isfinite(seg).all(axis=0)]
        seg = _clip(seg, self.dot_width, self.dot_height)  # a far-off segment costs nothing
        if seg.shape[1] == 0:
            return
        a, b = np.floor(seg[:2]), np.floor(seg[2:])
        steps = np.abs(b - a).max(axis=0).astype(np.intp)  # one dot per step on the long axis
        k = np.repeat(np.arange(steps.size), steps + 1)
        start = np.cumsum(steps + 1) - (steps + 1)
        t = (np.arange(k.size) - start[k]) / np.maximum(steps[k], 1)
        d = b - a
        self.dots(a[0, k] + np.rint(t * d[0, k]), a[1, k] + np.rint(t * d[1, k]), style)

    def line(self, x0: float, y0: float, x1: float, y1: float, style: str | None = None) -> None:
        """One straight segment; both end dots are set when they are on the canvas."""
        self.lines([x0], [y0], [x1], [y1], style)

    def circles(self, cx, cy, r, style: str | None = None) -> None:
        """Circle outlines of radius ``r`` (dots) around ``(cx, cy)``; arrays broadcast."""
        cx, cy, r = (a.ravel() for a in np.broadcast_arrays(
            *(np.asarray(v, np.float64) for v in (cx, cy, r))))
        if r.size == 0:
            return
        # Enough points that the outline has no gaps, but bounded for huge circles.
        big = float(np.nanmax(np.abs(r))) if np.isfinite(r).any() else 0.0
        n = int(min(max(8, math.ceil(2 * math.pi * big * 1.5)), 8 * (self.dot_width + 8)))
        ang = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        self.dots(cx[:, None] + r[:, None] * np.cos(ang), cy[:, None] + r[:, None] * np.sin(ang),
                  style)

    def circle(self, cx: float, cy: float, r: float, style: str | None = None) -> None:
        """One circle outline, radius ``r`` in dots."""
        self.circles([cx], [cy], [r], style)

    def render(self) -> Text:
        """The canvas as ``height`` lines of ``width`` characters; empty cells are spaces."""
        text = Text(no_wrap=True, overflow="crop")
        for row in range(self.height):
            if row:
                text.append("\n")
            run, run_style = [], ""
            for col in range(self.width):
                b = int(self.bits[row, col])
                glyph = self.chars[row, col]
                style = self.styles[row, col] if b or glyph else ""
                if style != run_style and run:
                    text.append("".join(run), run_style or None)
                    run = []
                run_style = style
                run.append(glyph or (chr(BRAILLE + b) if b else " "))
            if run:
                text.append("".join(run), run_style or None)
        return text


def _clip(seg: np.ndarray, w: float, h: float) -> np.ndarray:
    """Liang-Barsky: segments ``(4, K)`` clipped to ``[0, w) x [0, h)``, outside ones dropped."""
    x0, y0, x1, y1 = seg
    dx, dy = x1 - x0, y1 - y0
    t0, t1 = np.zeros_like(x0), np.ones_like(x0)
    keep = np.ones(x0.shape, bool)
    hi_x, hi_y = w - 1e-6, h - 1e-6
    for p, q in ((-dx, x0), (dx, hi_x - x0), (-dy, y0), (dy, hi_y - y0)):
        flat = p == 0
        keep &= ~(flat & (q < 0))
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(flat, 0.0, q / np.where(flat, 1.0, p))
        t0 = np.where(~flat & (p < 0), np.maximum(t0, r), t0)
        t1 = np.where(~flat & (p > 0), np.minimum(t1, r), t1)
    keep &= t0 <= t1
    t0, t1 = t0[keep], t1[keep]
    x0, y0, dx, dy = x0[keep], y0[keep], dx[keep], dy[keep]
    return np.stack([x0 + t0 * dx, y0 + t0 * dy, x0 + t1 * dx, y0 + t1 * dy])


def fit_length(a, n: int, dtype) -> np.ndarray:
    """``a`` as a flat ``(n,)`` array of ``dtype``: cut or zero-padded, so that a short or
    missing per-robot array in a frame never breaks the view."""
    a = np.asarray(a if a is not None else [], dtype=dtype).ravel()
    if a.size == n:
        return a
    out = np.zeros(n, dtype)
    out[: min(n, a.size)] = a[:n]
    return out


def robot_count(info: WorldInfo, frame: Frame) -> int:
    """Robots in a frame: the length of its flags, or of its positions if longer."""
    dim = max(1, int(info.dim))
    return max(np.asarray(frame.flags).size, np.asarray(frame.pos).size // dim)


def positions_xy(info: WorldInfo, frame: Frame) -> np.ndarray:
    """Robot positions ``(N, 2)`` in world units (x-y projection); NaN where unknown."""
    n, dim = robot_count(info, frame), max(1, int(info.dim))
    pos = np.asarray(frame.pos, np.float64).ravel()
    rows = min(n, pos.size // dim)
    xy = np.full((n, 2), np.nan)
    p = pos[: rows * dim].reshape(rows, dim)
    xy[:rows, : min(2, dim)] = p[:, :2]
    if dim == 1:
        xy[:rows, 1] = 0.0
    return xy


def robot_states(info: WorldInfo, frame: Frame) -> np.ndarray:
    """State code per robot ``(N,)`` (INACTIVE .. DEAD); the last rule that matches wins."""
    n = robot_count(info, frame)
    flags = fit_length(frame.flags, n, np.uint8)
    active = (flags & FLAG_ACTIVE).astype(bool)
    st = np.full(n, INACTIVE, np.int8)
    st[active] = ACTIVE
    st[active & (flags & FLAG_AT_GOAL).astype(bool)] = AT_GOAL
    st[active & fit_length(frame.stuck, n, bool)] = STUCK
    st[(flags & (FLAG_DAMAGED | FLAG_HIT)).astype(bool)] = COLLIDED
    st[fit_length(frame.ever_joined, n, bool) & ~fit_length(frame.joined, n, bool)] = DEAD
    return st


def current_stage(info: WorldInfo, frame: Frame) -> int:
    """The stage holding most active robots (else most joined robots, else stage 0)."""
    n, stages = robot_count(info, frame), max(1, int(info.stages))
    if n == 0:
        return 0
    flags = fit_length(frame.flags, n, np.uint8)
    stage = np.clip(fit_length(frame.stage, n, np.int64), 0, stages - 1)
    for pick in ((flags & FLAG_ACTIVE).astype(bool), fit_length(frame.joined, n, bool)):
        if pick.any():
            return int(np.bincount(stage[pick], minlength=stages).argmax())
    return 0


def link_pairs(xy: np.ndarray, reach: float, cap: int = MAX_LINKS) -> np.ndarray:
    """Index pairs ``(K, 2)`` of points ``xy (N, 2)`` at most ``reach`` apart, ``K <= cap``.

    A sweep over the points sorted by x: offset k compares each point with the k-th next
    one, and the sweep ends once no pair at that offset is within ``reach`` in x. Each
    offset is one vectorised pass, so a lattice of thousands of robots costs milliseconds,
    not the N^2 of all distances. Past ``cap`` an even sample of the pairs found is kept.
    """
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    n = len(xy)
    if n < 2 or not reach > 0 or cap <= 0:
        return np.zeros((0, 2), np.intp)
    order = np.argsort(xy[:, 0], kind="stable")
    p = xy[order]
    found, total = [], 0
    for k in range(1, min(n, _MAX_OFFSETS + 1)):
        if (p[k:, 0] - p[:-k, 0]).min() > reach:
            break  # sorted by x: every larger offset is farther still
        i = np.nonzero(((p[k:] - p[:-k]) ** 2).sum(axis=1) <= reach * reach)[0]
        found.append(np.stack([order[i], order[i + k]], axis=1))
        total += i.size
        if total >= 4 * cap:
            break  # plenty to sample from
    pairs = np.concatenate(found) if found else np.zeros((0, 2), np.intp)
    if len(pairs) > cap:
        pairs = pairs[np.linspace(0, len(pairs) - 1, cap).astype(np.intp)]
    return pairs


def view_box(info: WorldInfo, stage: int, view: str = "stage") -> tuple[float, float, float, float]:
    """World box ``(x0, y0, x1, y1)`` in units: one stage, or the whole corridor."""
    ext = np.asarray(info.extent, np.float64).ravel()
    w = float(ext[0]) if ext.size > 0 and np.isfinite(ext[0]) and ext[0] > 0 else 1.0
    h = float(ext[1]) if ext.size > 1 and np.isfinite(ext[1]) and ext[1] > 0 else w
    if view == "all":
        return 0.0, 0.0, w * max(1, int(info.stages)), h
    if view != "stage":
        raise ValueError(f"view must be 'stage' or 'all', not {view!r}")
    return stage * w, 0.0, (stage + 1) * w, h


def minimap(info: WorldInfo, frame: Frame, width: int, height: int, links: bool = True,
            view: str = "stage") -> Text:
    """The map as rich Text of ``width`` characters and at most ``height`` lines.

    The view box keeps its aspect ratio, so a wide corridor (``view="all"``) takes fewer
    lines than ``height``. ``view="stage"`` frames the stage where most active robots are.
    """
    width, height = max(1, int(width)), max(1, int(height))
    stage = current_stage(info, frame)
    x0, y0, x1, y1 = view_box(info, stage, view)
    bw, bh = x1 - x0, y1 - y0
    scale = min(2 * width / bw, 4 * height / bh) * (1 - 1e-9)  # dots per unit; edges stay in
    rows = int(min(height, max(1, math.ceil(bh * scale / 4))))
    cv = BrailleCanvas(width, rows)
    ox, oy = (cv.dot_width - bw * scale) / 2, (cv.dot_height - bh * scale) / 2

    def to_dots(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World ``(K, 2+)`` to dot x, y (y flipped: the world's y points up)."""
        p = np.asarray(p, np.float64).reshape(len(p), -1) if len(p) else np.zeros((0, 2))
        if p.shape[1] < 2:
            p = np.column_stack([p[:, :1], np.zeros(len(p))])
        return ox + (p[:, 0] - x0) * scale, oy + (y1 - p[:, 1]) * scale

    if view == "all":  # stage borders as dotted lines
        ys = np.arange(0, cv.dot_height, 2)
        for k in range(1, max(1, int(info.stages))):
            xs, _ = to_dots(np.array([[x0 + k * bw / info.stages, y0]]))
            cv.dots(np.full(ys.size, xs[0]), ys, STYLE_STAGE)

    dim = max(1, int(info.dim))
    obs = np.asarray(info.obstacles, np.float64).ravel()
    obs = obs[: obs.size // dim * dim].reshape(-1, dim)
    radii = fit_length(info.radii, len(obs), np.float64)
    if len(obs):
        ox_, oy_ = to_dots(obs)
        seen = (ox_ + radii * scale >= 0) & (ox_ - radii * scale < cv.dot_width)
        cv.circles(ox_[seen], oy_[seen], np.maximum(radii[seen] * scale, 0.0), STYLE_OBSTACLE)

    for x1_, y1_, x2_, y2_ in np.asarray(getattr(info, "walls", np.zeros((0, 4)))):
        (ax_, bx_), (ay_, by_) = to_dots(np.array([[x1_, y1_], [x2_, y2_]]))
        cv.line(ax_, ay_, bx_, by_, STYLE_OBSTACLE)

    xy = positions_xy(info, frame)
    states = robot_states(info, frame)
    rx, ry = to_dots(xy)
    if links and len(xy):
        act = np.nonzero(np.isin(states, (ACTIVE, AT_GOAL, STUCK, COLLIDED))
                         & (rx >= 0) & (rx < cv.dot_width) & np.isfinite(ry))[0]
        pairs = act[link_pairs(xy[act], LINK_FACTOR * float(info.desired))]
        if len(pairs):
            cv.lines(rx[pairs[:, 0]], ry[pairs[:, 0]], rx[pairs[:, 1]], ry[pairs[:, 1]], STYLE_LINK)

    goals = np.asarray(info.goals, np.float64).ravel()
    goals = goals[: goals.size // dim * dim].reshape(-1, dim)
    if len(goals):
        gx, gy = to_dots(goals)
        gr = float(info.goal_radius) * scale
        for g in sorted(range(len(goals)), key=lambda i: i == stage):  # current one last
            style = STYLE_GOAL if g == stage else STYLE_OTHER_GOAL
            if gr >= 1.5:
                cv.circle(gx[g], gy[g], gr, style)
            arm = np.arange(-2, 3)  # a small plus: visible even when the goal radius is not
            cv.dots(np.r_[gx[g] + arm, np.full(5, gx[g])], np.r_[np.full(5, gy[g]), gy[g] + arm],
                    style)

    for code in range(len(STATE_STYLES)):  # in state order: trouble wins a shared cell
        sel = states == code
        if sel.any():
            if STATE_GLYPHS[code] is None:
                cv.dots(rx[sel], ry[sel], STATE_STYLES[code])
            else:
                cv.marks(rx[sel], ry[sel], STATE_GLYPHS[code], STATE_STYLES[code])
    return cv.render()


def legend(width: int | None = None) -> Text:
    """The robot states by glyph, colour and name, broken between entries to fit
    ``width`` characters."""
    text, used = Text(no_wrap=True, overflow="ellipsis"), 0
    for name, style, glyph in zip(STATE_NAMES, STATE_STYLES, STATE_GLYPHS, strict=True):
        size = len(name) + 2
        if used and width is not None and used + 2 + size > width:
            text.append("\n")
            used = 0
        elif used:
            text.append("  ")
            used += 2
        text.append(f"{glyph or DOT_GLYPH} ", style)
        text.append(name, "dim")
        used += size
    return text
