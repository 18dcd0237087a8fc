"""``daedalus report RUN``: pictures, summary.json and report.md from a run record."""

from __future__ import annotations

import argparse
from pathlib import Path

from daedalus.cli.common import DefaultsHelp, positive_int, print_json
from daedalus.cli.errors import UserError


def tick_list(text: str) -> list[int]:
    """``"0,100,500"`` -> ``[0, 100, 500]`` (ticks >= 0)."""
    try:
        ticks = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated ticks like 0,100,500, got {text!r}") from None
    if not ticks or min(ticks) < 0:
        raise argparse.ArgumentTypeError(f"expected ticks >= 0, got {text!r}")
    return ticks


def add_parser(sub) -> None:
    p = sub.add_parser("report", help="pictures and metrics of a recorded run (record.dmr)",
                       formatter_class=DefaultsHelp)
    p.add_argument("run", help="run directory holding record.dmr")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output directory (default: RUN/report)")
    p.add_argument("--ticks", type=tick_list, default=None, metavar="T,T,...",
                   help="snapshot ticks (default: first, 1/3, 2/3 and last recorded tick)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--movie", nargs="?", const="", default=None, metavar="FILE",
                   help="also write a movie of the run: FILE.mp4 (needs imageio-ffmpeg) or "
                        "FILE.gif; without FILE, movie.mp4 in the output directory when an "
                        "ffmpeg is importable, else movie.gif")
    p.add_argument("--every", type=positive_int, default=10,
                   help="movie: draw every N-th recorded tick (the last always)")
    p.add_argument("--fps", type=float, default=10.0, help="movie: frames per second")
    p.add_argument("--width", type=positive_int, default=640, help="movie: width in pixels")
    p.set_defaults(func=main)


def main(args) -> int:
    from observer.report import ReportError, attach, make_report

    try:
        rep = make_report(args.run, args.out, args.ticks)
    except ReportError as exc:
        raise UserError(str(exc)) from None
    if args.movie is not None:
        rep["movie"] = _movie(args, Path(rep["report_md"]).parent)
        attach(rep, "movie", rep["movie"]["movie"])
    if args.json:
        print_json(rep)
        return 0
    ttg = "-" if rep["time_to_goal"] is None else rep["time_to_goal"]
    torn = " (torn record: up to the tear)" if rep["torn"] else ""
    print(f"{rep['run'] or args.run}: {rep['scenario']}, {rep['robots']} robots, "
          f"{rep['tick_frames']} ticks{torn}")
    print(f"  collisions {rep['collisions']}, connectivity {rep['connectivity']}, "
          f"reachability {rep['reachability']:.1f}%, time to goal {ttg}")
    if rep["survivors"]:
        print(f"  survivors per goal {rep['survivors']} (damaged {rep['damaged_survivors']})")
    print(f"  joins {rep['joins']}, rejoins {rep['rejoins']}, deaths {rep['deaths']}, "
          f"rule exchanges {rep['exchanges']}")
    print(f"  report: {rep['report_md']}")
    if args.movie is not None:
        m = rep["movie"]
        print(f"  movie: {m['movie']} ({m['frames']} frames, every {args.every} ticks, "
              f"{m['fps']:g} fps)")
    return 0


def _movie(args, out_dir: Path) -> dict:
    from daedalus.cli.common import progress_bar
    from observer.movie import MovieError, default_name, make_movie
    from world.record import RecordError, read

    path = Path(args.movie) if args.movie else out_dir / default_name()
    if path.suffix.lower() not in (".mp4", ".gif"):
        raise UserError(f"--movie {path}: write a .mp4 or a .gif")
    try:
        rec = read(args.run)
        with progress_bar(enabled=not args.json) as bar:
            task = bar.add_task("movie", total=None, info=str(path.name))

            def progress(done: int, total: int) -> None:
                bar.update(task, completed=done, total=total)

            return make_movie(rec, path, every=args.every, fps=args.fps, width=args.width,
                              progress=progress)
    except (MovieError, RecordError, OSError) as exc:
        raise UserError(str(exc)) from None
