"""Markdown tables and PNG figures of the Chapter 5 study, ours beside the thesis'.

Every table cell reads ``ours (thesis)``; ``-`` is "80% never reached the goal" (in at
least half of the runs, see ``observer.metrics.aggregate``), ``n/a`` a cell that was
not run (a ``--quick`` grid) or that the thesis does not report.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from observer.experiments.offline import paired_differences, write_csv, write_paired_csv
from observer.thesis_offline import COUNTS, TABLES, thesis_given, thesis_value


def _fmt(metric: str, v) -> str:
    if v is None:
        return "-"
    if metric == "reachability":
        return f"{v:.0f}%"
    if metric == "time_to_goal":
        return f"{v:.0f}"
    return f"{v:.1f}" if isinstance(v, float) and v != int(v) else f"{v:.0f}"


def _cell(rows: dict, law, safety, metric, r, o) -> str:
    ours = rows.get((law, safety, r, o))
    mine = "n/a" if ours is None else _fmt(metric, ours[metric])
    if not thesis_given(law, safety, metric, r, o):
        return f"{mine} (n/a)"
    return f"{mine} ({_fmt(metric, thesis_value(law, safety, metric, r, o))})"


def tables_markdown(rows: list[dict], title: str = "") -> str:
    """Tables 5.1-5.12 (9.1-9.4) and the summary Table 5.13 as markdown."""
    by = {(r["law"], r["safety_zone"], r["robots"], r["obstacles"]): r for r in rows}
    robots = sorted({r["robots"] for r in rows} | set(COUNTS))
    obstacles = sorted({r["obstacles"] for r in rows} | set(COUNTS))
    runs = sorted({r["runs"] for r in rows})
    steps = sorted({r["steps"] for r in rows})
    out = [f"# {title or 'Chapter 5 performance study'}", "",
           f"Each cell: ours (thesis). Ours: mean of {', '.join(map(str, runs))} runs of "
           f"{', '.join(map(str, steps))} steps; thesis: mean of 50 runs of 2000 steps. "
           "'-': 80% never reached the goal; n/a: not run / not reported.", ""]
    for number, law, safety, metric, caption in TABLES:
        if not any(k[0] == law and k[1] == safety for k in by):
            continue
        out += [f"## Table {number}: {caption}", "",
                "| robots \\ obstacles | " + " | ".join(map(str, obstacles)) + " |",
                "|---|" + "---|" * len(obstacles)]
        for r in robots:
            if not any((law, safety, r, o) in by for o in obstacles) and r not in (20, 100):
                continue
            out.append(f"| {r} | " + " | ".join(_cell(by, law, safety, metric, r, o)
                                                for o in obstacles) + " |")
        out.append("")
    out += ["## Table 5.13: summary, 40-100 robots with 100 obstacles, ours (thesis)", "",
            "| | " + " | ".join(f"{law} {n}" for law in ("newtonian", "lj")
                                for n in (40, 60, 80, 100)) + " |",
            "|---|" + "---|" * 8]
    for metric in ("collisions", "connectivity", "reachability", "time_to_goal"):
        out.append(f"| {metric} | " + " | ".join(
            _cell(by, law, False, metric, n, 100) for law in ("newtonian", "lj")
            for n in (40, 60, 80, 100)) + " |")
    out.append("")
    return "\n".join(out)


def plot_series(rows: list[dict], safety: bool, out_dir: Path) -> list[Path]:
    """Figs 5.4/5.5 (or 5.7/5.8 with the safety zone): connectivity and % at goal over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series = [r for r in rows if r["safety_zone"] == safety and "at_goal_series" in r]
    if not series:
        return []
    names = ("5.7", "5.8") if safety else ("5.4", "5.5")
    paths = []
    colours = {"newtonian": "tab:orange", "lj": "tab:blue"}
    styles = {20: "--", 100: "-"}
    for fig_no, key, ylabel in ((names[0], "connectivity_series", "largest connected component"),
                                (names[1], "at_goal_series", "% of robots at the goal")):
        fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
        for r in sorted(series, key=lambda r: (r["law"], r["robots"])):
            y = np.asarray(r[key])
            ax.plot(np.arange(1, y.size + 1), y, color=colours[r["law"]],
                    ls=styles.get(r["robots"], ":"),
                    label=f"{r['law']}, {r['robots']} robots, {r['obstacles']} obstacles")
        ax.set_xlabel("time step")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        zone = " with safety zone" if safety else ""
        ax.set_title(f"Fig {fig_no}: {ylabel} over time{zone} "
                     f"(mean of {series[0]['runs']} runs)", fontsize=10)
        fig.tight_layout()
        path = Path(out_dir) / f"fig-{fig_no}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths


def headline_text(rows: list[dict]) -> str:
    """Reachability (% of the robots within 4 R at the end) of every cell without the
    safety zone, a row per law and swarm size, a column per obstacle count: the grid's
    headline on the terminal (tables.md has every metric beside the thesis)."""
    cells = [r for r in rows if not r["safety_zone"]]
    if not cells:
        cells = rows
    obstacles = sorted({r["obstacles"] for r in cells})
    keys = sorted({(r["law"], r["robots"]) for r in cells})
    at = {(r["law"], r["robots"], r["obstacles"]): r["reachability"] for r in cells}
    head = ["law", "robots", *[f"{o} obst." for o in obstacles]]
    body = [[law, str(n), *[("-" if (law, n, o) not in at else f"{at[(law, n, o)]:.0f}%")
                            for o in obstacles]] for law, n in keys]
    widths = [max(len(x) for x in col) for col in zip(head, *body)]
    line = "  ".join
    out = ["reachability at the end of the permitted time (no safety zone):",
           line(h.ljust(w) for h, w in zip(head, widths))]
    out += [line(c.ljust(w) for c, w in zip(cells_, widths)) for cells_ in body]
    return "\n".join(out)


def write_outputs(out: Path, rows: list[dict], safety, title: str, wall: float,
                  workers: int) -> tuple[list[dict], list[Path], Path]:
    """The study's files in ``out``: offline.csv, paired.csv, tables.md and the plots of
    each safety setting; returns ``(paired differences, files, tables.md)``."""
    pairs = paired_differences(rows)
    files = [write_csv(rows, out / "offline.csv"), write_paired_csv(pairs, out / "paired.csv")]
    md = out / "tables.md"
    md.write_text(tables_markdown(rows, title) + f"\nWall time: {wall:.0f} s with "
                  f"{workers} workers.\n", encoding="utf-8")
    files.append(md)
    for s in safety:
        files += plot_series(rows, s, out)
    return pairs, files, md
