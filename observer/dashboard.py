"""The observer's dashboard: one rich renderable per frame, for live runs and replays.

``render`` only draws; the loop that reads keys, fetches frames and refreshes a
``rich.live.Live`` belongs to the caller, which keeps this module free of I/O and easy to
test by rendering into a recording console. Keys the caller maps: ``1``..``7`` pick the
sort column (``next_sort``), ``r`` reverses it, ``q`` quits, and in a replay ``space``
pauses and ``+``/``-`` change the speed.
"""

from __future__ import annotations

import numpy as np
from rich import box
from rich.console import Console, ConsoleOptions, Group, RenderableType, RenderResult
from rich.constrain import Constrain
from rich.measure import Measurement
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

from observer.minimap import (
    DEAD,
    STATE_STYLES,
    current_stage,
    fit_length,
    legend,
    minimap,
    robot_count,
    robot_states,
)
from observer.view import (
    FLAG_ACTIVE,
    FLAG_AT_GOAL,
    FLAG_DAMAGED,
    SORT_COLUMNS,
    Frame,
    WorldInfo,
)
from world.options import OPEN_WARNING

_HEADERS = ("id", "worthiness", "mutation %", "stage", "collided", "stuck", "rules")
_MIN_MAP_WIDTH = 30  # narrower than this beside the table: stack the map above it
_MAX_INVALID_ROWS = 6
_MIN_SUMMARY_WIDTH = 26  # a summary panel narrower than this cuts its values


def next_sort(key_char: str, current: str) -> str:
    """The sort column for a key press: ``'1'``..``'7'`` pick ``SORT_COLUMNS[k - 1]``; any
    other key keeps ``current``."""
    if len(key_char) == 1 and "1" <= key_char <= str(len(SORT_COLUMNS)):
        return SORT_COLUMNS[int(key_char) - 1]
    return current


def _columns(info: WorldInfo, frame: Frame) -> dict[str, np.ndarray]:
    """Per-robot table columns, each ``(N,)``; mutation in percent of the allele range."""
    n = robot_count(info, frame)
    flags = fit_length(frame.flags, n, np.uint8)
    return {
        "id": np.arange(n),
        "worthiness": fit_length(frame.worthiness, n, np.float64),
        "mutation": 100.0 * fit_length(frame.mutation_rate, n, np.float64),
        "stage": fit_length(frame.stage, n, np.int64),
        "collided": (flags & FLAG_DAMAGED).astype(bool),
        "stuck": fit_length(frame.stuck, n, bool),
        "rules": fit_length(frame.rules_version, n, np.int64),
    }


def sort_order(info: WorldInfo, frame: Frame, sort: str = "id",
               descending: bool = False) -> np.ndarray:
    """Robot ids ``(N,)`` in display order; ties (and NaN, which sorts last) by id."""
    if sort not in SORT_COLUMNS:
        raise ValueError(f"sort must be one of {SORT_COLUMNS}, not {sort!r}")
    cols = _columns(info, frame)
    key = cols[sort].astype(np.float64)
    nan = np.isnan(key)
    key = np.where(nan, 0.0, -key if descending else key)
    return np.lexsort((cols["id"], key, nan))  # last key is primary: NaN after numbers


def _num(v: float, fmt: str) -> str:
    return format(v, fmt) if np.isfinite(v) else "—"



def _header(info: WorldInfo, frame: Frame, sort: str, descending: bool, paused: bool,
            source: str) -> Panel:
    replay = source == "replay"

    def line(*items: tuple[str, str, str]) -> Text:
        text = Text(no_wrap=True, overflow="ellipsis")
        for i, (label, value, style) in enumerate(items):
            text.append(("   " if i else "") + (f"{label} " if label else ""), "dim")
            text.append(value, style)
        return text

    # Most changing first, so a narrow terminal cuts the run name rather than the tick.
    top = line(("tick", str(frame.tick), "bold cyan"), ("state", frame.state, "bold"),
               ("", _num(frame.rate, ".1f") + " ticks/s" + (" (replay speed)" if replay else ""),
                "bold"),
               ("source", source, "bold magenta" if replay else "bold green"))
    if paused:
        top.append("   ⏸ PAUSED", "bold reverse yellow")
    run = line(("run", info.run or "—", "bold"), ("scenario", info.scenario or "—", "bold"),
               ("sorted by", f"{sort} {'▼' if descending else '▲'}", "italic"))
    if info.security:
        is_open = info.security == "open"
        run.append("   security ", "dim")
        run.append(OPEN_WARNING if is_open else info.security,
                   "bold reverse red" if is_open else "bold green")
    keys = "1-7 sort · r reverse · q quit" + (" · space pause · +/- speed" if replay else "")
    help_ = Text(keys, "dim", no_wrap=True, overflow="ellipsis")
    # One title whoever draws it (daedalus run, observe, replay): what it shows, and which run.
    title = f"daedalus {'replay' if replay else 'run'} {info.run or ''}".rstrip()
    return Panel(Group(top, run, help_), title=title, title_align="left", border_style="cyan")


def _kv(rows: list[tuple[str, RenderableType]]) -> Table:
    grid = Table.grid(padding=(0, 2))
    grid.add_column(style="dim", no_wrap=True, min_width=max((len(k) for k, _ in rows), default=0))
    grid.add_column(no_wrap=True, overflow="ellipsis")
    for k, v in rows:
        grid.add_row(k, v)
    return grid


def _agents(info: WorldInfo, frame: Frame) -> list[tuple[str, RenderableType]]:
    n = robot_count(info, frame)
    joined = fit_length(frame.joined, n, bool)
    dead = fit_length(frame.ever_joined, n, bool) & ~joined
    return [
        ("live", Text(f"{int(joined.sum())} / {n}", "bold green")),
        ("dead", Text(str(int(dead.sum())), STATE_STYLES[DEAD] if dead.any() else "")),
        ("rejoined", str(int(frame.rejoins))),
        ("deaths", str(int(frame.deaths))),
    ]


def _swarm(info: WorldInfo, frame: Frame) -> list[tuple[str, RenderableType]]:
    n = robot_count(info, frame)
    flags = fit_length(frame.flags, n, np.uint8)
    surv = Text(no_wrap=True, overflow="ellipsis")
    for s, v in enumerate(frame.survivors):
        surv.append(("  " if s else "") + f"g{s + 1} ", "dim")
        surv.append(str(v), "bold")
    collided = int((flags & FLAG_DAMAGED).astype(bool).sum())
    at_goal = ((flags & FLAG_AT_GOAL) > 0) & ((flags & FLAG_ACTIVE) > 0)  # as Frame.at_goal_pct
    return [
        ("connectivity", f"{int(frame.lcc)} (lcc)"),
        ("at goal", f"{100.0 * float(at_goal.sum()) / max(1, n):.1f} %"),
        ("collided", Text(str(collided), "bold red" if collided else "")),
        ("survivors", surv if frame.survivors else Text("—", "dim")),
        ("exchanges", str(int(frame.exchanges))),
    ]


def _invalid(frame: Frame) -> list[tuple[str, RenderableType]]:
    items = sorted(dict(frame.invalid or {}).items(), key=lambda kv: (-int(kv[1]), str(kv[0])))
    if not items:
        return [("none", "")]
    rows: list[tuple[str, RenderableType]] = [
        (str(k), Text(str(int(v)), "bold yellow")) for k, v in items[:_MAX_INVALID_ROWS]]
    if len(items) > _MAX_INVALID_ROWS:
        rows.append((f"… {len(items) - _MAX_INVALID_ROWS} more", ""))
    return rows


class _Summary:
    """Agents, swarm and invalid-message panels: side by side and of equal height, or one
    above the other when the console is too narrow for three."""

    def __init__(self, info: WorldInfo, frame: Frame):
        self.parts = (("agents", _agents(info, frame)), ("swarm", _swarm(info, frame)),
                      ("invalid messages", _invalid(frame)))

    def __rich_console__(self, console: Console, options: ConsoleOptions) -> RenderResult:
        side = options.max_width >= 3 * _MIN_SUMMARY_WIDTH
        height = max(len(rows) for _, rows in self.parts) + 2 if side else None
        panels = [Panel(_kv(rows), title=title, title_align="left", height=height,
                        border_style="blue") for title, rows in self.parts]
        if not side:
            yield from panels
            return
        row = Table.grid(expand=True, padding=(0, 1))
        for _ in panels:
            row.add_column(ratio=1)
        row.add_row(*panels)
        yield row


def _agent_table(info: WorldInfo, frame: Frame, sort: str, descending: bool,
                 max_rows: int) -> tuple[Group, str, int]:
    """The sorted agent table (with its trailer line), its title and its height in lines."""
    cols = _columns(info, frame)
    order = sort_order(info, frame, sort, descending)
    states = robot_states(info, frame)
    shown = order[: max(0, int(max_rows))]
    table = Table(box=box.SIMPLE_HEAD, show_edge=False, pad_edge=False, header_style="bold")
    id_width = len(str(max(0, len(order) - 1))) + (2 if sort == "id" else 0)
    for name, head in zip(SORT_COLUMNS, _HEADERS, strict=True):
        mark = (" ▼" if descending else " ▲") if name == sort else ""
        table.add_column(head + mark, justify="left" if name == "id" else "right", no_wrap=True,
                         min_width=id_width if name == "id" else None)  # ids never squeezed
    for i in shown:
        table.add_row(
            Text(str(i), STATE_STYLES[states[i]]), _num(cols["worthiness"][i], ".1f"),
            _num(cols["mutation"][i], ".2f"), str(cols["stage"][i]),
            Text("yes", "bold red") if cols["collided"][i] else Text("·", "dim"),
            Text("yes", "bold yellow") if cols["stuck"][i] else Text("·", "dim"),
            str(cols["rules"][i]))
    body: list[RenderableType] = [table]
    if len(order) == 0:
        body.append(Text("no robots", "dim"))
    elif len(order) > len(shown):
        body.append(Text(f"… {len(order) - len(shown)} more", "dim"))
    lines = 2 + len(shown) + (len(body) - 1)  # header, rule, rows, trailer
    joined = fit_length(frame.joined, len(states), bool)
    return Group(*body), f"agent table · {int(joined.sum())} joined", lines


class _Body:
    """Minimap beside the agent table, or above it when the terminal is narrow; the
    split needs the width, which only the console knows at render time."""

    def __init__(self, info: WorldInfo, frame: Frame, sort: str, descending: bool,
                 max_rows: int, view: str, links: bool):
        self.info, self.frame, self.view, self.links = info, frame, view, links
        self.body, self.title, lines = _agent_table(info, frame, sort, descending, max_rows)
        self.table_height = lines + 2  # borders

    def _table_panel(self, height: int | None = None) -> Panel:
        return Panel(self.body, title=self.title, title_align="left", border_style="blue",
                     height=height)

    def _map_panel(self, console: Console, width: int, height: int | None) -> Panel:
        stage = current_stage(self.info, self.frame)
        where = (f"stage {stage + 1}/{max(1, self.info.stages)}" if self.view == "stage"
                 else f"all {max(1, self.info.stages)} stages")
        inner = max(1, width - 4)  # borders and padding
        key = legend(inner)
        # Map lines: the panel's height less borders and legend; stacked, a sensible cap.
        lines = max(1, (height - 2 - len(key.split())) if height else 16)
        text = minimap(self.info, self.frame, inner, lines, self.links, self.view)
        return Panel(Group(text, key), title=f"minimap · {where}", title_align="left",
                     width=width, height=height, border_style="green")

    def __rich_console__(self, console: Console, options: ConsoleOptions) -> RenderResult:
        total = options.max_width
        table_w = min(total, Measurement.get(console, options, self._table_panel()).maximum)
        map_w = total - table_w - 1
        if map_w >= _MIN_MAP_WIDTH:
            height = max(self.table_height, 8)
            grid = Table.grid(padding=(0, 1))
            grid.add_column(width=map_w)
            grid.add_column(width=table_w)
            grid.add_row(self._map_panel(console, map_w, height), self._table_panel(height))
            yield grid
        else:
            yield self._map_panel(console, total, None)
            yield self._table_panel()


def render(info: WorldInfo, frame: Frame, *, sort: str = "id", descending: bool = False,
           paused: bool = False, source: str = "live", width: int | None = None,
           max_rows: int = 20, view: str = "stage", links: bool = True) -> Group:
    """The whole dashboard for one frame: header, agents / swarm / invalid-message panels,
    the minimap and the agent table (``max_rows`` rows at most, then "… N more").

    ``sort`` is one of ``SORT_COLUMNS``; ``source`` is ``"live"`` or ``"replay"`` (which
    adds the replay keys to the help line); ``width`` caps the width in characters
    (default: the console's); ``view`` and ``links`` go to ``minimap``.
    """
    if sort not in SORT_COLUMNS:
        raise ValueError(f"sort must be one of {SORT_COLUMNS}, not {sort!r}")
    if view not in ("stage", "all"):  # fail here, not later inside Live's refresh
        raise ValueError(f"view must be 'stage' or 'all', not {view!r}")
    parts = Group(_header(info, frame, sort, descending, paused, source), _Summary(info, frame),
                  _Body(info, frame, sort, descending, max_rows, view, links))
    return Group(Constrain(parts, width)) if width else parts
