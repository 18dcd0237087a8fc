"""``daedalus report RUN``: pictures, summary.json and report.md from a run record."""

from __future__ import annotations

import argparse

from daedalus.cli.common import DefaultsHelp, print_json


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
    p.set_defaults(func=main)


def main(args) -> int:
    from daedalus.cli.main import UserError
    from observer.report import ReportError, make_report

    try:
        rep = make_report(args.run, args.out, args.ticks)
    except ReportError as exc:
        raise UserError(str(exc)) from None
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
    return 0
