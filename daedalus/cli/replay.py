"""``daedalus replay RUN``: play a run record in the dashboard (speed, pause).

Keys: space pauses, + and - double or halve the speed, 1-7 sort the agent table,
r reverses, q quits. ``--no-dashboard`` prints one line per ``--every`` ticks.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from daedalus.cli.common import positive_int
from daedalus.cli.errors import UserError
from observer.view import SORT_COLUMNS


def add_parser(sub) -> None:
    p = sub.add_parser("replay", help="play a run record in the dashboard")
    p.add_argument("run", type=Path, help="run directory (holds record.dmr)")
    p.add_argument("--speed", type=float, default=30.0, help="ticks per second")
    p.add_argument("--start", type=int, default=0, help="first tick to show")
    p.add_argument("--sort", choices=SORT_COLUMNS, default="id",
                   help="agent table column (default id; keys 1-7 change it)")
    p.add_argument("--no-dashboard", action="store_true", help="plain lines instead")
    p.add_argument("--every", type=positive_int, default=100,
                   help="plain mode: a line every N ticks")
    p.set_defaults(func=main)


def frames(rec, start: int = 0):
    """Yield ``(frame, index)`` for every recorded tick from ``start``; cumulative counters
    (survivors, exchanges, deaths, rejoins) as the live dashboard would have shown them."""
    from observer.view import frame_from_tick

    survivors: list[int] = []
    exchanges = 0
    events = sorted(rec.events, key=lambda e: e["tick"])
    deaths = rejoins = 0
    e_i = 0
    for i, t in enumerate(rec.ticks):
        while e_i < len(events) and events[e_i]["tick"] <= t["tick"]:
            deaths += events[e_i]["kind"] == "death"
            rejoins += events[e_i]["kind"] == "rejoin"
            e_i += 1
        survivors += [int(v) for _s, v, _d in t.get("closed", [])]
        exchanges += len(t.get("exchanges", []))
        if t["tick"] < start:
            continue
        yield frame_from_tick(t, rec.n, rec.dim, state="replay", survivors=survivors,
                              exchanges=exchanges, deaths=deaths, rejoins=rejoins), i


def main(args) -> int:
    from observer.view import info_from_header
    from world.record import RecordError, read

    if args.speed <= 0:
        raise UserError("--speed must be > 0 ticks per second")
    try:
        rec = read(args.run)
    except (RecordError, OSError) as exc:
        raise UserError(str(exc)) from None
    if rec.header is None:
        raise UserError(f"{args.run}: the record has no header")
    info = info_from_header(rec.header)
    if rec.torn:
        print(f"note: the record is torn after tick {rec.ticks[-1]['tick'] if rec.ticks else 0}; "
              "replaying up to the tear", file=sys.stderr)
    if args.no_dashboard or not sys.stdout.isatty():
        for f, _ in frames(rec, args.start):
            if f.tick % args.every == 0 or f.tick == rec.ticks[-1]["tick"]:
                print(_line(f))
        return 0
    from rich.console import Console
    from rich.live import Live

    from observer.dashboard import next_sort, render
    from observer.keys_input import Keys

    speed, paused, sort, desc = args.speed, False, args.sort, False
    it = frames(rec, args.start)
    frame = None
    with Keys() as keys, Live(console=Console(), refresh_per_second=10, screen=True) as live:
        next_at = time.monotonic()
        while True:
            if not paused and time.monotonic() >= next_at:
                step = next(it, None)
                if step is None:
                    break
                frame = step[0]
                frame.rate = speed
                next_at += 1.0 / speed
            if frame is not None:
                live.update(render(info, frame, sort=sort, descending=desc, paused=paused,
                                   source="replay"))
            key = keys.read(min(0.1, max(0.0, next_at - time.monotonic())))
            if key == "q":
                break
            if key == " ":
                paused = not paused
                next_at = time.monotonic()
            elif key == "+":
                speed *= 2.0
            elif key == "-":
                speed = max(0.25, speed / 2.0)
            elif key == "r":
                desc = not desc
            elif key:
                sort = next_sort(key, sort)
    # The dashboard's screen is gone with it: leave the last frame's line behind.
    if frame is not None:
        print(f"replay of {args.run} stopped at {_line(frame)}")
    return 0


def _line(f) -> str:
    """One frame in a line (connectivity: the largest connected group at that tick)."""
    return (f"tick {f.tick} connectivity {f.lcc} (largest group) at goal {f.at_goal_pct:.0f}% "
            f"collided {f.collided} survivors {f.survivors} exchanges {f.exchanges}")
