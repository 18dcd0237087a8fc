"""The cul-de-sac study's files: ``culdesac.csv`` and ``culdesac.md`` (docs/culdesac.md)."""

from __future__ import annotations

import csv
from pathlib import Path

CSV_FIELDS = ("goal_model", "escape", "reading", "patience", "seeds", "ticks", "escaped",
              "escape_rate", "escape_se", "reached_goal", "goal_rate", "goal_se",
              "mean_escape_tick", "escape_tick_se", "around", "through", "through_share",
              "through_se", "exit_x-", "exit_x+", "exit_y-", "exit_y+", "collided",
              "collided_rate", "collided_se", "mutation_events", "seconds")


def write_csv(rows: list[dict], path: Path) -> Path:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            flat = {**r, **{f"exit_{s}": v for s, v in r["exits"].items()}}
            w.writerow({k: "" if flat.get(k) is None else flat.get(k) for k in CSV_FIELDS})
    return path


def _pct(p, se) -> str:
    return "-" if p is None else f"{100 * p:.1f} ± {100 * se:.1f}"


def markdown(rows: list[dict], title: str) -> str:
    head = ("| goal model | escape | reading | patience | escaped % | reached goal % | "
            "mean escape tick | around / through | exits x- / x+ / y- / y+ | collided % |")
    lines = [f"# {title}", "", head, "|" + "---|" * 10]
    for r in rows:
        t = ("-" if r["mean_escape_tick"] is None else f"{r['mean_escape_tick']:.0f}"
             + ("" if r["escape_tick_se"] is None else f" ± {r['escape_tick_se']:.0f}"))
        ex = r["exits"]
        lines.append(
            f"| {r['goal_model']} | {r['escape']} | {r['reading']} | {r['patience']} | "
            f"{_pct(r['escape_rate'], r['escape_se'])} | {_pct(r['goal_rate'], r['goal_se'])} "
            f"| {t} | {r['around']} / {r['through']} | "
            f"{ex['x-']} / {ex['x+']} / {ex['y-']} / {ex['y+']} | "
            f"{_pct(r['collided_rate'], r['collided_se'])} |")
    lines += ["", "Rates over the seeds with binomial standard errors; escape = the robot left "
              "the trap box (docs/culdesac.md); through = it was inside an obstacle's disc at "
              "some tick up to its escape, around = it never was; exits: the side of the box "
              "it left by (x- is the mouth, x+ the base)."]
    return "\n".join(lines) + "\n"


def write_outputs(out: Path, rows: list[dict], title: str, wall: float,
                  workers: int) -> list[Path]:
    """culdesac.csv and culdesac.md (the table, then the wall time) in ``out``."""
    md = out / "culdesac.md"
    md.write_text(markdown(rows, title) + f"\nWall time: {wall:.0f} s with "
                  f"{workers} worker(s).\n", encoding="utf-8")
    return [write_csv(rows, out / "culdesac.csv"), md]
