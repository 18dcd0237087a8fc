"""``daedalus observe``: attach a live dashboard to a running world (read-only).

Attach at any time, kill at any time: the observer publishes nothing the world waits
for. Keys: 1-7 sort the agent table, r reverses, q quits. ``--no-dashboard`` prints
one plain line per second instead (scripts, CI).
"""

from __future__ import annotations

import sys
import time

from agents.protocol.transport import add_zenoh_arguments
from daedalus.cli.common import open_client_session, print_json
from daedalus.cli.errors import UserError
from daedalus.cli.security_opts import add_client_security
from observer.view import SORT_COLUMNS


def add_parser(sub) -> None:
    p = sub.add_parser("observe", help="live dashboard of a running world (read-only)")
    add_zenoh_arguments(p)
    add_client_security(p, run_dir=True)
    p.add_argument("--run", default=None, help="run name (default: the only live run)")
    p.add_argument("--sort", choices=SORT_COLUMNS, default="id",
                   help="agent table column (default id; keys 1-7 change it)")
    p.add_argument("--no-dashboard", action="store_true", help="plain log lines instead")
    p.add_argument("--duration", type=float, default=None,
                   help="detach after this many seconds (default: when the run ends)")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to find the world")
    p.add_argument("--json", action="store_true", help="print the last frame's summary as JSON")
    p.set_defaults(func=main)


def _line(feed, frame) -> str:
    if frame is None:
        return f"run {feed.run}: {feed.state}, no telemetry yet"
    live = int(frame.joined.sum())
    dead = int((frame.ever_joined & ~frame.joined).sum())
    return (f"run {feed.run} tick {frame.tick} {frame.state} {frame.rate:.1f} ticks/s | "
            f"agents live {live} dead {dead} rejoined {frame.rejoins} | connectivity "
            f"{frame.lcc} (largest group) | at goal {frame.at_goal_pct:.0f}% | collided "
            f"{frame.collided} | "
            f"survivors per goal {_goals(frame.survivors)} | invalid "
            f"{sum(frame.invalid.values())}")


def _goals(survivors) -> str:
    """``"58, 51, 47"`` (the robots that reached each closed stage's goal), or "none yet"."""
    vals = [int(v) for v in (survivors or [])]
    return ", ".join(map(str, vals)) if vals else "none yet"


def main(args) -> int:

    from observer.live import LiveFeed, ObserverError

    session = open_client_session(args, "observer")
    with session:
        try:
            feed = LiveFeed(session, args.run, timeout=args.timeout)
        except (ObserverError, ValueError) as exc:
            raise UserError(str(exc)) from None
        try:
            frame = _watch(feed, args)
        finally:
            feed.close()
    if args.json:
        print_json({"run": feed.run, "state": feed.state, "frames": feed.received,
                    "security": feed.info.security if feed.info is not None else None,
                    "tick": None if frame is None else frame.tick,
                    "invalid_telemetry": feed.invalid})
    return 0


def _watch(feed, args):
    end = None if args.duration is None else time.monotonic() + args.duration
    plain = args.no_dashboard or not sys.stdout.isatty()
    frame = None
    if plain:
        while not feed.ended and (end is None or time.monotonic() < end):
            frame, _ = feed.latest()
            print(_line(feed, frame), flush=True)
            time.sleep(1.0)  # one line per second is the point of plain mode
        frame, _ = feed.latest()
        print(_line(feed, frame), flush=True)
        return frame
    from rich.console import Console
    from rich.live import Live

    from observer.dashboard import next_sort, render
    from observer.keys_input import Keys

    sort, desc = args.sort, False
    console = Console()
    with Keys() as keys, Live(console=console, refresh_per_second=8, screen=True) as live:
        while not feed.ended and (end is None or time.monotonic() < end):
            frame, _ = feed.latest()
            if frame is not None:
                live.update(render(feed.info, frame, sort=sort, descending=desc, source="live"))
            key = keys.read(0.15)
            if key == "q":
                break
            if key == "r":
                desc = not desc
            elif key:
                sort = next_sort(key, sort)
    frame = feed.latest()[0]
    # The dashboard's screen is gone with it: leave the last frame's line behind.
    print(_line(feed, frame), flush=True)
    return frame
