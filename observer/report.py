"""``daedalus report RUN``: everything computed from one run record, as PNGs and a summary.

Reads ``RUN/record.dmr`` (``world.record``), measures it with
``observer.metrics.from_record`` (the batch engine's accumulator, never a second
implementation) and writes into ``RUN/report`` (or ``out_dir``):

- ``snapshots.png``: the world at a few ticks (obstacles at true radius, goals with their
  4 R reach circle, robots green / red (damaged) / grey (inactive), links within 1.5 R);
- ``trajectories.png``: every robot's path over the run;
- ``timeline.png``: largest connected component and % at goal per tick;
- ``survivors.png``: survivors per closed stage, damaged stacked (only if a stage closed);
- ``exchanges.png``: who taught whom (directed rule-exchange graph);
- ``summary.json`` and ``report.md``.

World views show the stages the swarm visited (a corridor run that never left stage 1
is drawn as one 1600 x 950 stage, not as the whole 8000 x 950 corridor); 3-D worlds are
drawn as their x-y projection. Units are world units (R = desired distance).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from observer.metrics import RunMetrics, from_record
from observer.view import FLAG_ACTIVE, FLAG_AT_GOAL, FLAG_DAMAGED, WorldInfo, info_from_header
from world import record as wrecord

DPI = 120
GREEN, RED, GREY = "#2ca02c", "#d62728", "#8c8c8c"
OBSTACLE = "#b0b0b0"


class ReportError(ValueError):
    """A run directory that cannot be reported on (no record, unreadable record)."""


@dataclass
class State:
    """One robot configuration to draw: tick, pos ``(N, D)`` (units), flags ``(N,)`` u8."""

    tick: int
    pos: np.ndarray
    flags: np.ndarray
    lcc: int | None


@dataclass
class Run:
    """A decoded record. ticks ``(T,)``; pos ``(T, N, D)``; flags and stage ``(T, N)``;
    exchanges ``(N, N)`` counts of rule messages sender -> receiver; start ``(N, D)``."""

    rec: wrecord.Record
    info: WorldInfo
    ticks: np.ndarray
    pos: np.ndarray
    flags: np.ndarray
    stage: np.ndarray
    exchanges: np.ndarray
    start: np.ndarray
    goal_size: float


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _u8(raw, n: int) -> np.ndarray:
    a = np.frombuffer(raw, np.uint8) if raw else np.zeros(0, np.uint8)
    return a if a.size == n else np.zeros(n, np.uint8)


def load_run(run_dir: str | Path) -> Run:
    """Read and decode ``run_dir/record.dmr`` (or a record file); ReportError if unusable."""
    path = Path(run_dir)
    if path.is_dir() and not (path / "record.dmr").is_file():
        raise ReportError(f"{path}: no run record (record.dmr) in this directory")
    if not path.exists():
        raise ReportError(f"{path}: no run record (no such directory or file)")
    try:
        rec = wrecord.read(path)
    except (wrecord.RecordError, OSError) as exc:
        raise ReportError(str(exc)) from None
    try:
        info = info_from_header(rec.header)
    except (KeyError, TypeError, ValueError) as exc:
        raise ReportError(f"{path}: unusable record header ({exc})") from None
    n, d = rec.n, rec.dim
    ex = np.zeros((n, n), np.int64)
    for t in rec.ticks:
        for e in t.get("exchanges") or []:
            s, r = int(e[0]), int(e[1])
            if 0 <= s < n and 0 <= r < n:
                ex[s, r] += 1
    start = rec.header.get("start")
    start = np.frombuffer(start, "<f8").reshape(n, d) if start else np.zeros((n, d))
    stage = np.array([np.frombuffer(t["stage"], "<i4") if t.get("stage") else np.zeros(n, "<i4")
                      for t in rec.ticks], np.int64).reshape(-1, n)
    return Run(
        rec=rec, info=info, ticks=np.array([int(t["tick"]) for t in rec.ticks], np.int64),
        pos=rec.positions(), flags=np.array([_u8(t["flags"], n) for t in rec.ticks],
                                            np.uint8).reshape(-1, n),
        stage=stage, exchanges=ex, start=start,
        goal_size=float(rec.header["scenario"].get("goal", {}).get("size", 20.0)))


def states_at(run: Run, ticks: list[int] | None = None) -> list[State]:
    """The states to snapshot: the recorded frame at or before each requested tick
    (tick 0 or earlier = the start positions of the header); default first, 1/3, 2/3 and
    last recorded frame. A record without ticks gives the start only."""
    n = run.rec.n
    start = State(0, run.start, np.full(n, FLAG_ACTIVE, np.uint8), None)
    if not len(run.ticks):
        return [start]
    if ticks is None:
        t = len(run.ticks)
        idx = sorted({0, t // 3, (2 * t) // 3, t - 1})
    else:
        idx = []
        for want in ticks:
            k = int(np.searchsorted(run.ticks, want, side="right")) - 1
            idx.append(-1 if want <= 0 or k < 0 else k)
    return [start if k < 0 else State(int(run.ticks[k]), run.pos[k], run.flags[k],
                                      int(run.rec.ticks[k]["lcc"])) for k in idx]


def _colours(flags: np.ndarray) -> np.ndarray:
    """Per robot colour ``(N,)``: grey inactive, red damaged, green otherwise."""
    active = (flags & FLAG_ACTIVE).astype(bool)
    damaged = (flags & FLAG_DAMAGED).astype(bool)
    return np.where(~active, GREY, np.where(damaged, RED, GREEN))


def _view(run: Run) -> tuple[float, float, float, float]:
    """``(x0, x1, y0, y1)``: the stages visited, grown to every recorded position."""
    info = run.info
    visited = int(run.stage.max()) + 1 if run.stage.size else 1
    visited = min(max(visited, 1), info.stages)
    x0, x1, y0, y1 = 0.0, visited * float(info.extent[0]), 0.0, float(info.extent[1])
    pts = [run.start[:, :2]] + ([run.pos[..., :2].reshape(-1, 2)] if run.pos.size else [])
    allp = np.concatenate(pts)
    allp = allp[np.isfinite(allp).all(axis=1)]
    if allp.size:
        m = info.desired * 0.5
        x0, y0 = min(x0, allp[:, 0].min() - m), min(y0, allp[:, 1].min() - m)
        x1, y1 = max(x1, allp[:, 0].max() + m), max(y1, allp[:, 1].max() + m)
    return x0, x1, y0, y1


def _panel_size(view, width: float) -> tuple[float, float]:
    """(width, height) in inches of one world panel ``width`` wide (0.8 in of it for the
    axis labels) at equal aspect."""
    x0, x1, y0, y1 = view
    return width, max(1.4, (width - 0.8) * (y1 - y0) / max(x1 - x0, 1e-9))


def _draw_world(ax, run: Run, view) -> None:
    """Obstacles (true radius), goals (squares) and their reach circles."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Rectangle

    info = run.info
    x0, x1, y0, y1 = view
    ob, rad = info.obstacles[:, :2], info.radii
    keep = ((ob[:, 0] + rad >= x0) & (ob[:, 0] - rad <= x1)
            & (ob[:, 1] + rad >= y0) & (ob[:, 1] - rad <= y1))
    ax.add_collection(PatchCollection([Circle(c, r) for c, r in zip(ob[keep], rad[keep])],
                                      facecolor=OBSTACLE, edgecolor="#808080", lw=0.3,
                                      zorder=1))
    ax.add_collection(PatchCollection(_wall_patches(info.walls, info.wall_radius),
                                      facecolor="#505050", edgecolor="none", zorder=1))
    h = max(run.goal_size, 0.008 * (x1 - x0)) / 2.0  # true size, but never a speck
    for k in range(1, info.stages):
        if x0 < k * info.extent[0] < x1:
            ax.axvline(k * info.extent[0], color="0.55", ls=":", lw=0.8, zorder=0)
    for g in info.goals[:, :2]:
        if x0 - info.goal_radius <= g[0] <= x1 + info.goal_radius:
            ax.add_patch(Rectangle(g - h, 2 * h, 2 * h, fc="#1f77b4", ec="#0b3d66", zorder=2))
            ax.add_patch(Circle(g, info.goal_radius, fill=False, ec="#1f77b4", ls="--", lw=0.9,
                                zorder=2))
    ax.set(xlim=(x0, x1), ylim=(y0, y1), aspect="equal", xlabel="x (units)", ylabel="y (units)")


def _wall_patches(walls: np.ndarray, half: np.ndarray) -> list:
    """Each wall at its true thickness: a rectangle along its axis and two round ends."""
    from matplotlib.patches import Circle, Polygon

    out = []
    for (x1, y1, x2, y2), h in zip(walls, half):
        d = np.array([x2 - x1, y2 - y1])
        n = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-12) * h
        a, b = np.array([x1, y1]), np.array([x2, y2])
        out += [Polygon([a + n, b + n, b - n, a - n]), Circle(a, h), Circle(b, h)]
    return out


def _links(pos: np.ndarray, active: np.ndarray, dist: float) -> np.ndarray:
    """Segments ``(L, 2, 2)`` (x-y) between active robots within ``dist`` (rows in chunks,
    so 10 000 robots stay within a few MB)."""
    p, segs = pos[active], [np.zeros((0, 2, 2))]
    for a in range(0, len(p), 256):
        d = np.linalg.norm(p[a:a + 256, None, :] - p[None, :, :], axis=-1)
        i, j = np.nonzero(d <= dist)
        i += a
        segs.append(np.stack([p[i[i < j], :2], p[j[i < j], :2]], axis=1))
    return np.concatenate(segs)


def _dot(colour, label: str, marker: str = "o", edge: str = "k", ms: float = 7):
    """A legend marker (no line)."""
    from matplotlib.lines import Line2D

    return Line2D([], [], ls="", marker=marker, mfc=colour, mec=edge, mew=0.5, ms=ms, label=label)


def _world_legend(fig) -> None:
    from matplotlib.lines import Line2D

    items = [_dot(GREEN, "robot"), _dot(RED, "damaged"), _dot(GREY, "inactive"),
             _dot(OBSTACLE, "obstacle", edge="#808080", ms=10),
             _dot("#1f77b4", "goal", "s", "#0b3d66"),
             Line2D([], [], ls="--", color="#1f77b4", label="goal reach (4 R)"),
             Line2D([], [], color="#444444", lw=0.8, label="link (<= 1.5 R)")]
    wide = fig.get_figwidth() >= 11
    fig.legend(handles=items, loc="outside lower center", ncol=len(items) if wide else 4,
               frameon=False, fontsize=9)


def plot_snapshots(run: Run, states: list[State], path: Path) -> Path:
    """World snapshots in one PNG: one column of wide panels for long worlds (corridor),
    else a grid of two columns."""
    from matplotlib.collections import LineCollection

    plt = _plt()
    view = _view(run)
    wide = (view[1] - view[0]) > 2.0 * (view[3] - view[2])
    cols = 1 if wide or len(states) == 1 else 2
    rows = math.ceil(len(states) / cols)
    pw, ph = _panel_size(view, 14.0 if wide else 6.0 if cols == 2 else 8.0)
    fig, axes = plt.subplots(rows, cols, figsize=(pw * cols, (ph + 0.7) * rows + 0.8), dpi=DPI,
                             squeeze=False, layout="constrained")
    n, dist = run.rec.n, 1.5 * run.info.desired
    ms = 22 if n <= 100 else 8
    for ax, st in zip(axes.flat, states):
        _draw_world(ax, run, view)
        active = (st.flags & FLAG_ACTIVE).astype(bool)
        ax.add_collection(LineCollection(_links(st.pos, active, dist), colors="#444444",
                                         linewidths=0.5, alpha=0.7, zorder=3))
        ax.scatter(st.pos[:, 0], st.pos[:, 1], s=ms, c=_colours(st.flags), edgecolors="k",
                   linewidths=0.3, zorder=4)
        damaged = int(((st.flags & FLAG_DAMAGED) > 0).sum())
        at = int(((st.flags & FLAG_AT_GOAL) > 0).sum())
        ax.set_title(f"tick 0: start positions of the {n} robots" if st.lcc is None else
                     f"tick {st.tick}: largest component {st.lcc}/{n}, at goal {at}, "
                     f"damaged {damaged}, inactive {int((~active).sum())}", fontsize=10)
    for ax in list(axes.flat)[len(states):]:
        ax.axis("off")
    fig.suptitle(_run_title(run, "world snapshots"), fontsize=12)
    _world_legend(fig)
    return _save(fig, path)


def plot_trajectories(run: Run, path: Path) -> Path:
    """Every robot's path (thin lines, colour per robot), start (open circle) and end
    (filled, coloured by final state) over the obstacles."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    plt = _plt()
    view = _view(run)
    wide = (view[1] - view[0]) > 2.0 * (view[3] - view[2])
    pw, ph = _panel_size(view, 14.0 if wide else 8.0)
    fig, ax = plt.subplots(figsize=(pw, ph + 1.0), dpi=DPI, layout="constrained")
    _draw_world(ax, run, view)
    n = run.rec.n
    if len(run.ticks):
        step = max(1, len(run.ticks) // 2000)
        path_xy = np.concatenate([run.start[None, :, :2], run.pos[::step, :, :2],
                                  run.pos[-1:, :, :2]])  # (T', N, 2)
        cmap = plt.get_cmap("turbo")
        ax.add_collection(LineCollection(path_xy.transpose(1, 0, 2),
                                         colors=cmap(np.linspace(0.05, 0.95, n)),
                                         linewidths=0.7, alpha=0.85, zorder=3))
        end, end_c = run.pos[-1], _colours(run.flags[-1])
    else:
        end, end_c = run.start, np.full(n, GREEN)
    ms = 18 if n <= 100 else 6
    ax.scatter(run.start[:, 0], run.start[:, 1], s=ms, facecolors="white", edgecolors="k",
               linewidths=0.6, zorder=4)
    ax.scatter(end[:, 0], end[:, 1], s=ms, c=end_c, edgecolors="k", linewidths=0.4, zorder=5)
    path_key = Line2D([], [], color="tab:purple", lw=0.8, label="path (colour per robot)")
    fig.legend(handles=[_dot("white", "start"), _dot(GREEN, "end"), _dot(RED, "end, damaged"),
                        _dot(GREY, "end, inactive"), path_key],
               loc="outside lower center", ncol=5, frameon=False, fontsize=9)
    last = int(run.ticks[-1]) if len(run.ticks) else 0
    ax.set_title(_run_title(run, f"trajectories, ticks 0-{last}"), fontsize=11)
    return _save(fig, path)


def plot_timeline(run: Run, m: RunMetrics, path: Path) -> Path:
    """Two panels over ticks: largest connected component (robots) and % at goal, with
    the 80% time-to-goal line and stage closures."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), dpi=DPI, sharex=True)
    n, t = run.rec.n, run.ticks
    closes = [int(tk["tick"]) for tk in run.rec.ticks if tk.get("closed")]
    if len(t):
        a1.step(t, m.connectivity_series, where="post", color="tab:blue", lw=1.2, zorder=3,
                label="largest connected component")
        a2.plot(t, m.at_goal_series, color=GREEN, lw=1.2, zorder=3, label="% of robots at goal")
    else:
        for ax in (a1, a2):
            ax.text(0.5, 0.5, "no ticks recorded", transform=ax.transAxes, ha="center",
                    va="center", color="0.4")
    a1.axhline(n, color="0.75", ls=":", lw=1, label=f"all robots ({n})")
    a1.set_ylim(0, n * 1.08 + 0.5)
    a1.set_ylabel("robots")
    a1.set_title(f"connectivity (minimum {m.connectivity} of {n} robots)", fontsize=10)
    a2.axhline(80, color="0.5", ls="--", lw=1, label="80% (time to goal)")
    if m.time_to_goal is not None:
        a2.axvline(m.time_to_goal, color="tab:orange", lw=1,
                   label=f"time to goal = {m.time_to_goal}")
    a2.set_ylim(-2, 105)
    a2.set_ylabel("% at goal")
    a2.set_xlabel("tick")
    a2.set_title(f"at goal (final reachability {m.reachability:.1f}%)", fontsize=10)
    for ax in (a1, a2):
        for k, c in enumerate(closes):
            ax.axvline(c, color="tab:purple", lw=0.8, alpha=0.6,
                       label="stage closed" if k == 0 else None)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9, frameon=False)
    fig.suptitle(_run_title(run, "connectivity and goal over time"), fontsize=12)
    fig.tight_layout()
    return _save(fig, path)


def plot_survivors(run: Run, m: RunMetrics, path: Path) -> Path:
    """Bar per closed stage: undamaged survivors (green) with damaged survivors (red)
    stacked on top; the height is every robot that reached that goal."""
    plt = _plt()
    stages = [int(c[0]) for tk in run.rec.ticks for c in tk.get("closed") or []]
    surv, dmg = np.array(m.survivors, float), np.array(m.damaged_survivors, float)
    x = np.arange(len(surv))
    fig, ax = plt.subplots(figsize=(max(5.0, 1.1 * len(x) + 3), 4.2), dpi=DPI)
    ax.bar(x, surv - dmg, color=GREEN, label="undamaged survivors")
    ax.bar(x, dmg, bottom=surv - dmg, color=RED, label="damaged survivors")
    for k, (s, d) in enumerate(zip(surv, dmg)):
        ax.text(k, s + 0.01 * run.rec.n + 0.1, f"{int(s)}" + (f" ({int(d)} dmg)" if d else ""),
                ha="center", va="bottom", fontsize=9)
    ax.axhline(run.rec.n, color="0.6", ls=":", lw=1, label=f"robots at start ({run.rec.n})")
    ax.set_xticks(x, [f"goal {s + 1}" for s in stages[: len(x)]])
    ax.set_ylim(0, run.rec.n * 1.15 + 1)
    ax.set_xlim(-0.8, max(len(x), 1) - 0.2)
    ax.set_ylabel("robots reaching the goal")
    ax.set_xlabel("stage closed")
    ax.legend(loc="upper right", fontsize=9)
    ax.set_title(_run_title(run, "survivors per stage"), fontsize=11)
    fig.tight_layout()
    return _save(fig, path)


def plot_exchanges(run: Run, path: Path) -> Path:
    """Directed who-taught-whom graph: robots on a circle (id order), an arrow sender ->
    receiver per pair, width and colour by the number of rule messages delivered."""
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.patches import FancyArrowPatch

    plt = _plt()
    n, ex = run.rec.n, run.exchanges
    fig, ax = plt.subplots(figsize=(8, 7.4), dpi=DPI, layout="constrained")
    ang = np.pi / 2 - 2 * np.pi * np.arange(n) / max(n, 1)
    xy = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    final = run.flags[-1] if len(run.ticks) else np.full(n, FLAG_ACTIVE, np.uint8)
    node_s = 260 if n <= 40 else 120 if n <= 100 else 20
    ax.scatter(xy[:, 0], xy[:, 1], s=node_s, c=_colours(final), edgecolors="k", linewidths=0.5,
               zorder=3)
    if n <= 100:
        for k in range(n):
            ax.text(*xy[k], str(k), ha="center", va="center", fontsize=7 if n <= 40 else 5,
                    zorder=4)
    total = int(ex.sum())
    pairs = np.argwhere(ex * (1 - np.eye(n, dtype=np.int64)) > 0)
    if total == 0:
        ax.text(0, 0, "no rule exchanges in this run", ha="center", va="center", fontsize=13,
                color="0.35", bbox=dict(boxstyle="round", fc="white", ec="0.7"))
    else:
        norm = Normalize(1, max(int(ex.max()), 2))
        cmap = ListedColormap(plt.get_cmap("plasma_r")(np.linspace(0.15, 1.0, 256)))
        shrink = math.sqrt(node_s) / 2 + 1
        for s, r in sorted(pairs.tolist(), key=lambda p: ex[p[0], p[1]]):
            c = int(ex[s, r])
            ax.add_patch(FancyArrowPatch(
                xy[s], xy[r], arrowstyle="-|>", mutation_scale=9, connectionstyle="arc3,rad=0.12",
                color=cmap(norm(c)), lw=0.6 + 2.4 * norm(c), alpha=0.85,
                shrinkA=shrink, shrinkB=shrink, zorder=2))
        cb = fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.7,
                          pad=0.02, label="rule messages sender -> receiver")
        cb.ax.yaxis.get_major_locator().set_params(integer=True)
        taught = ex.sum(axis=1)
        top = np.argsort(-taught)[:3]
        ax.text(0.0, -1.22, "most taught: " + ", ".join(f"robot {k} ({taught[k]})" for k in top
                                                         if taught[k]),
                ha="center", va="top", fontsize=9)
    ax.set_xlim(-1.3, 1.3)
    ax.set_ylim(-1.35, 1.25)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.legend(handles=[_dot(GREEN, "robot (final state)"), _dot(RED, "damaged"),
                       _dot(GREY, "inactive")], loc="lower left", fontsize=8, frameon=False)
    ax.set_title(_run_title(run, "who taught whom") + f"\n{total} rule messages delivered, "
                 f"{len(pairs)} sender -> receiver pairs (robots in id order)", fontsize=11)
    return _save(fig, path)


def _run_title(run: Run, what: str) -> str:
    info = run.info
    torn = (", torn record" if run.rec.torn else "") + (", x-y view" if info.dim > 2 else "")
    return f"{info.run or 'run'} ({info.scenario}, {info.n} robots{torn}): {what}"


def _save(fig, path: Path) -> Path:
    fig.savefig(path)
    _plt().close(fig)
    return Path(path)


def summarize(run: Run, m: RunMetrics) -> dict:
    """``RunMetrics.summary()`` plus the run's facts: name, scenario, tick frames, deaths /
    joins / rejoins counted from the events, rule exchanges, torn and end state."""
    rec = run.rec
    kinds = [e.get("kind") for e in rec.events]
    out = dict(m.summary())
    out.update(
        run=run.info.run, scenario=run.info.scenario, robots=rec.n, seed=rec.header.get("seed"),
        seed_given=((rec.header.get("scenario") or {}).get("world") or {}).get("seed"),
        tick_frames=len(rec.ticks), last_tick=int(run.ticks[-1]) if len(run.ticks) else 0,
        joins=kinds.count("join"), rejoins=kinds.count("rejoin"), deaths=kinds.count("death"),
        events=len(rec.events), exchanges=int(run.exchanges.sum()), torn=bool(rec.torn),
        ended=rec.end is not None, end_state=None if rec.end is None else rec.end.get("state"))
    return out


CAPTIONS = {
    "snapshots": "World at the snapshot ticks: obstacles (grey, true radius), goals and 4 R "
                 "reach, robots green / red (damaged) / grey (inactive), links within 1.5 R.",
    "trajectories": "Every robot's path, start (open circle) to end (coloured by final state).",
    "timeline": "Largest connected component (robots) and % of robots at the goal per tick.",
    "survivors": "Robots reaching each closed goal, damaged survivors stacked in red.",
    "exchanges": "Who taught whom: rule messages delivered, sender -> receiver.",
    "movie": "The run frame by frame: the stage where most robots are, robots coloured by "
             "state (legend in the frame), a scale bar of R.",
}


def make_report(run_dir, out_dir=None, snapshots=None) -> dict:
    """Report on ``run_dir``: pictures, ``summary.json`` and ``report.md`` in ``out_dir``
    (default ``run_dir/report``). ``snapshots``: ticks to draw (None = first, 1/3, 2/3,
    last). Returns the summary dict plus ``pictures`` ({name: path}), ``summary_json``,
    ``report_md`` and ``out_dir``. Raises ReportError when there is no usable record."""
    run_dir = Path(run_dir)
    run = load_run(run_dir)
    base = run_dir if run_dir.is_dir() else run_dir.parent
    out = Path(out_dir) if out_dir is not None else base / "report"
    out.mkdir(parents=True, exist_ok=True)
    m = from_record(run.rec)
    pics = {
        "snapshots": plot_snapshots(run, states_at(run, snapshots), out / "snapshots.png"),
        "trajectories": plot_trajectories(run, out / "trajectories.png"),
        "timeline": plot_timeline(run, m, out / "timeline.png"),
    }
    if m.survivors:
        pics["survivors"] = plot_survivors(run, m, out / "survivors.png")
    pics["exchanges"] = plot_exchanges(run, out / "exchanges.png")
    summary = summarize(run, m)
    summary["pictures"] = {k: p.name for k, p in pics.items()}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    (out / "report.md").write_text(_markdown(summary, pics), encoding="utf-8")
    result = dict(summary)
    result.update(pictures={k: str(p) for k, p in pics.items()},
                  summary_json=str(out / "summary.json"), report_md=str(out / "report.md"),
                  out_dir=str(out))
    return result


def attach(rep: dict, name: str, path) -> dict:
    """Add the file ``path`` (written after the report, e.g. the movie) to the report
    ``rep`` returned by :func:`make_report`: listed under ``name`` in ``summary.json``'s
    pictures and linked from ``report.md`` (relative to the report's folder). Returns
    ``rep`` with ``pictures[name]`` set."""
    out = Path(rep["out_dir"])
    link = Path(os.path.relpath(Path(path).resolve(), out.resolve())).as_posix()
    summary = json.loads(Path(rep["summary_json"]).read_text(encoding="utf-8"))
    summary["pictures"][name] = link
    Path(rep["summary_json"]).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    Path(rep["report_md"]).write_text(_markdown(summary, summary["pictures"]), encoding="utf-8")
    rep["pictures"][name] = str(path)
    return rep


def _markdown(s: dict, pics: dict) -> str:
    ttg = "-" if s["time_to_goal"] is None else s["time_to_goal"]
    lines = [f"# Run report: {s['run'] or 'run'}", "",
             f"Scenario `{s['scenario']}`, {s['robots']} robots, seed {_seed_text(s)}, "
             f"{s['tick_frames']} tick frames (last tick {s['last_tick']}).", ""]
    if s["torn"]:
        lines += ["**The record is torn**: it ends in a partial frame (the run crashed or is "
                  "still being written); everything below covers the ticks before the tear.", ""]
    elif not s["ended"]:
        lines += ["The record has no end frame (the run did not end cleanly).", ""]
    lines += ["| metric | value |", "|---|---|",
              f"| collisions (robots) | {s['collisions']} |",
              f"| connectivity (min largest component) | {s['connectivity']} |",
              f"| reachability (% at goal at the end) | {s['reachability']:.1f} |",
              f"| time to goal (ticks to 80% at goal) | {ttg} |",
              f"| survivors per goal (damaged) | {s['survivors'] or '-'} "
              f"({s['damaged_survivors'] or '-'}) |",
              f"| joins / rejoins / deaths | {s['joins']} / {s['rejoins']} / {s['deaths']} |",
              f"| rule exchanges | {s['exchanges']} |", "", "## Pictures", ""]
    for k, p in pics.items():
        link = p if isinstance(p, str) and "/" in p else Path(p).name
        lines.append(f"- [`{Path(p).name}`]({link}): {CAPTIONS[k]}")
    if "survivors" not in pics:
        lines.append("- (no survivors chart: no stage closed in this record)")
    return "\n".join(lines) + "\n"


def _seed_text(s: dict) -> str:
    """The seed the user gave (the run directory's ``-sN``), then the world's own seed
    derived from it (``observer.batch.env_seeds``: run 0 of ``daedalus batch --seed N``)."""
    given, world = s.get("seed_given"), s.get("seed")
    if given is None or given == world:
        return f"{world}"
    return f"{given} (the world's seed derived from it: {world})"

