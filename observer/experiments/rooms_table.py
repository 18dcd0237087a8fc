"""The rooms experiment's tables (``rooms.md``, the README's and results.md's block):
markdown from its rows, read back from an artifact as well as from a fresh run, and the
files a run writes (``rooms.md``, ``rooms.csv``)."""

from __future__ import annotations

import csv
from pathlib import Path


def fmt(x, se=None, spec=".1f") -> str:
    """``x`` (or a dash for none) with its standard error, in format ``spec``."""
    if x is None:
        return "–"
    return f"{x:{spec}}" + (f" ± {se:{spec.lstrip('+')}}" if se is not None else "")


def title(result: dict) -> str:
    """The table's title from a result (or an artifact's raw part)."""
    walls = (f", {result['walls']} walls, {result['obstacles']} obstacles"
             if "walls" in result else "")
    return (f"Rooms ({result.get('scenario')}: {result.get('robots')} robots{walls}, "
            f"{result.get('steps')} steps; {result.get('runs')} paired runs from seed "
            f"{result.get('seed')})")


def markdown(rows: list[dict], title: str) -> str:
    n_rooms = len(rows[0]["rooms_entered"]) if rows else 0
    lines = [f"### {title}", "",
             "| curve | survivors (of robots) | vs offline rules (paired) | better / worse runs "
             "| clean survivors (never collided) | clean, vs offline rules (paired) "
             "| first at goal (tick) | mean time to goal (tick) | collided |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        paired = (fmt(r.get("paired_difference"), r.get("paired_se"), "+.2f")
                  if "paired_difference" in r else "–")
        paired_c = (fmt(r.get("paired_clean_difference"), r.get("paired_clean_se"), "+.2f")
                    if "paired_clean_difference" in r else "–")
        bw = f"{r['better_runs']} / {r['worse_runs']}" if "better_runs" in r else "–"
        lines.append(f"| {r['label']} | {fmt(r['survivors'], r['se'], '.2f')} "
                     f"(of {r['robots']}) | {paired} | {bw} | "
                     f"{fmt(r.get('clean_survivors'), r.get('clean_survivors_se'), '.2f')} | "
                     f"{paired_c} | "
                     f"{fmt(r['first_arrival'], r['first_arrival_se'], '.0f')} "
                     f"({r['runs_with_arrival']} of {r['runs']} runs) | "
                     f"{fmt(r['mean_arrival'], r['mean_arrival_se'], '.0f')} | "
                     f"{fmt(r['collided'], r['collided_se'])} |")
    lines += ["", "Room changes per run (mean ± SE): by a door, or through a wall (the step "
              "passed within a wall's half thickness of its axis: a collision):", "",
              "| curve | by a door | through a wall | share by doors |", "|---|---|---|---|"]
    for r in rows:
        share = r.get("door_share_pct")
        lines.append(f"| {r['label']} | {fmt(r.get('door_crossings'), r.get('door_crossings_se'))}"
                     f" | {fmt(r.get('wall_crossings'), r.get('wall_crossings_se'))} | "
                     f"{'–' if share is None else f'{share:.1f}%'} |")
    lines += ["", "Robots that ever entered each room (mean over runs ± SE; room = "
              "row x columns + column from the bottom-left, 400 x 400):", "",
              "| curve | " + " | ".join(f"room {k}" for k in range(n_rooms)) + " |",
              "|---|" + "---|" * n_rooms]
    for r in rows:
        cells = [fmt(m, s) for m, s in zip(r["rooms_entered"], r["rooms_se"])]
        lines.append(f"| {r['label']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_tables(out: Path, rows: list[dict], result: dict) -> tuple[Path, Path]:
    """``out/rooms.md`` (the table) and ``out/rooms.csv`` (every run's survivors, one row
    per curve and seed); their paths."""
    md, table = out / "rooms.md", out / "rooms.csv"
    md.write_text(markdown(rows, title(result)), encoding="utf-8")
    with open(table, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["curve", "seed_index", "survivors"])
        for r in rows:
            for k, s in enumerate(r["survivors_runs"]):
                w.writerow([r["label"], k, s])
    return md, table
