"""Markdown tables and PNG plots of the Chapter 6-7 studies, ours beside the thesis'.

A run's own files (one table and plot per figure, the CSV, the JSON) come first; then
docs/results.md's blocks, generated from ``experiment online``'s artifact (``daedalus
tables``): the survivors at the fifth goal of every curve beside the thesis; the share
of the survivors that had collided, per goal, beside the thesis' "the collision rates
were not affected" (seed line 1191); every paired comparison at the fifth goal; and,
when the artifact has them, the learner's rules events per run and its losses.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from observer.experiments import losses_report
from observer.thesis_online import ROBOTS, TABLE_7_1, THESIS_ONLINE, UPPER_BOUND

TITLES = {
    "6.3": "Fig 6.3: % of survivors that collided on the way to each goal",
    "6.4": "Fig 6.4: robots surviving to each goal (no obstructed perception)",
    "7.2": "Fig 7.2: robots surviving, obstructed perception",
    "7.3": "Fig 7.3: homogeneous DAEDALUS, five mutation rates",
    "7.4": "Fig 7.4: heterogeneous DAEDALUS (rates not exchanged)",
    "7.5": "Fig 7.5: extended heterogeneous DAEDALUS (rates travel with the rules)",
    "table-7.1": "Table 7.1: survivors per mutation rate at each goal",
    "beyond": "Beyond the thesis (§9.3): warnings, credit assignment, gas escape",
}


def _thesis(figure: str, label: str, goal: int) -> str:
    entry = THESIS_ONLINE.get(figure, {}).get(label)
    if entry is None or goal not in entry[1]:
        return ""
    unit, values, _text = entry
    v = values[goal]
    bound = "<= " if (figure, label) in UPPER_BOUND else ""
    if unit.startswith("%"):
        return f"{bound}{v:g}%"
    return f"{bound}{v:g}"


def _metric(figure: str) -> str:
    return "colliding_pct" if figure == "6.3" else "survivors"


def figure_markdown(figure: str, rows: list[dict]) -> str:
    out = [f"## {TITLES[figure]}", ""]
    if figure == "table-7.1":
        return "\n".join(out + table_7_1_markdown(rows[0]))
    runs = rows[0]["runs"]
    robots = rows[0]["robots"]
    metric = _metric(figure)
    head = "% colliding (thesis)" if metric == "colliding_pct" else "survivors (thesis)"
    ours = ("% colliding" if metric == "colliding_pct"
            else "mean survivors (share of the robots)")
    out += [f"Mean of {runs} runs, {robots} robots; {head.split(' (')[0]} at goals 1-5. Each "
            f"cell: ours, as {ours}; then, after `thesis`, the thesis' number where its text "
            "gives one.", "",
            "| curve | " + " | ".join(f"goal {g}" for g in range(1, 6)) + " | exchanges/run |",
            "|---|" + "---|" * 6]
    for r in rows:
        cells = []
        for g in range(5):
            v = r[metric][g] if g < len(r[metric]) else None
            mine = "-" if v is None else (f"{v:.1f}%" if metric == "colliding_pct"
                                          else f"{v:.1f} ({100 * v / robots:.0f}%)")
            th = _thesis(figure, r["label"], g + 1)
            cells.append(f"{mine} · thesis {th}" if th else mine)
        out.append(f"| {r['label']} | " + " | ".join(cells) + f" | {r['exchanges_per_run']:.0f} |")
    out.append("")
    paired = [r for r in rows if r.get("paired")]
    if paired:
        out += ["Paired differences in survivors (curve - baseline, same seeds): mean +- "
                "standard error; runs better / worse.", "",
                "| curve | baseline | " + " | ".join(f"goal {g}" for g in range(1, 6)) + " |",
                "|---|---|" + "---|" * 5]
        for r, p in [(row, p) for row in paired
                     for p in row.get("paired_all") or [row["paired"]]]:
            cells = []
            for g in range(5):
                if g >= len(p["difference"]):
                    cells.append("-")
                    continue
                se = "n/a" if p["se"][g] is None else f"{p['se'][g]:.2f}"
                cells.append(f"{p['difference'][g]:+.2f} +- {se} "
                             f"({p['better_runs'][g]}/{p['worse_runs'][g]})")
            out.append(f"| {r['label']} | {p['baseline']} | " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out)


def table_7_1_markdown(row: dict) -> list[str]:
    rates = ["1%", "3%", "5%", "7%", "9%"]
    out = [f"Extended heterogeneous DAEDALUS, mean of {row['runs']} runs. Each cell: ours by the "
           "rate carried on arrival / ours by starting group (thesis).", "",
           "| reached | " + " | ".join(rates) + " | total |", "|---|" + "---|" * 6]
    for g in range(6):
        now, grp = row["by_rate"][g], row["by_group"][g]
        th = TABLE_7_1[g]
        name = "start" if g == 0 else f"goal {g}"
        cells = [f"{a:.1f} / {b:.1f} ({t})" for a, b, t in zip(now, grp, th)]
        out.append(f"| {name} | " + " | ".join(cells) + f" | {sum(now):.1f} ({sum(th)}) |")
    out.append("")
    return out


def write_csv(results: dict[str, list[dict]], path: Path) -> Path:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["figure", "curve", "goal", "runs", "robots", "survivors", "survivors_std",
                    "surviving_pct", "colliding_pct", "thesis"])
        for fig, rows in results.items():
            for r in rows:
                for g in range(len(r["survivors"])):
                    w.writerow([fig, r["label"], g + 1, r["runs"], r["robots"],
                                round(r["survivors"][g], 3), round(r["survivors_std"][g], 3),
                                round(r["surviving_pct"][g], 2),
                                None if r["colliding_pct"][g] is None
                                else round(r["colliding_pct"][g], 2),
                                _thesis(fig, r["label"], g + 1)])
    return Path(path)


def plot_figure(figure: str, rows: list[dict], out_dir: Path) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metric = _metric(figure)
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    goals = list(range(0, 6))
    if figure == "table-7.1":
        row = rows[0]
        for j, rate in enumerate(["1%", "3%", "5%", "7%", "9%"]):
            line, = ax.plot(goals, [row["by_rate"][g][j] for g in goals], marker="o",
                            label=f"{rate} (ours)")
            ax.plot(goals, [TABLE_7_1[g][j] for g in goals], ls=":", color=line.get_color(),
                    label=f"{rate} (thesis)")
        ax.set_ylabel("robots carrying the rate")
    else:
        for r in rows:
            if metric == "colliding_pct":
                ys = [v if v is not None else float("nan") for v in r[metric]]
                line, = ax.plot(range(1, 6), ys, marker="o", label=f"{r['label']} (ours)")
            else:
                line, = ax.plot(goals, [r["robots"]] + r[metric], marker="o",
                                label=f"{r['label']} (ours)")
            entry = THESIS_ONLINE.get(figure, {}).get(r["label"])
            if entry:
                unit, values, _ = entry
                for g, v in values.items():
                    y = v * r["robots"] / 100.0 if unit == "% surviving" else v
                    ax.plot([g], [y], marker="*", ms=12, color=line.get_color(), ls="none")
        ax.set_ylabel("% of survivors that collided" if metric == "colliding_pct"
                      else "robots reaching the goal")
        ax.plot([], [], marker="*", ms=10, color="0.3", ls="none", label="thesis (text)")
    ax.set_xlabel("goal")
    ax.set_xticks(goals if metric != "colliding_pct" else range(1, 6))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(TITLES[figure], fontsize=10)
    fig.tight_layout()
    path = Path(out_dir) / f"fig-{figure}.png"
    fig.savefig(path)
    plt.close(fig)
    return path


def headline_text(figure: str, rows: list[dict]) -> str:
    """Survivors per goal of every curve and the figure's paired gains, as plain text for
    the terminal (the same numbers as online.md's tables)."""
    if not rows:
        return ""
    runs = rows[0]["runs"]
    head = ["curve", *[f"goal {g}" for g in range(1, 6)]]
    body = [[r["label"], *[f"{v:.1f}" for v in r["survivors"][:5]]] for r in rows]
    widths = [max(len(str(x)) for x in col) for col in zip(head, *body)]
    line = "  ".join
    out = [f"figure {figure}: robots surviving to each goal (of {rows[0]['robots']}, mean of "
           f"{runs} runs)", line(h.ljust(w) for h, w in zip(head, widths))]
    out += [line(c.ljust(w) for c, w in zip(cells, widths)) for cells in body]
    for r in rows:
        for p in r.get("paired_all") or ([r["paired"]] if r.get("paired") else []):
            se = p["se"][-1]
            out.append(f"paired at goal 5: {r['label']} - {p['baseline']} = "
                       f"{p['difference'][-1]:+.2f} +- {'n/a' if se is None else f'{se:.2f}'} "
                       f"({p['better_runs'][-1]} runs better, {p['worse_runs'][-1]} worse)")
    return "\n".join(out)


def figure_report(figure: str, rows: list[dict], out: Path,
                  world: tuple[float, float]) -> tuple[list[str], list[Path]]:
    """One figure's part of online.md (its table, then its loss table) and its pictures
    (the curves, and where the robots were lost in a world of ``world`` = (width,
    height)), written into ``out``."""
    md = [figure_markdown(figure, rows), *losses_report.loss_markdown(rows)]
    files = [plot_figure(figure, rows, out)]
    pic = losses_report.plot_losses(figure, rows, out, *world)
    if pic is not None:
        files.append(pic)
    return md, files


def write_outputs(out: Path, results: dict[str, list[dict]], md: list[str]) -> list[Path]:
    """online.md (the figures' parts, ``md``), online.csv and online.json in ``out``."""
    (out / "online.md").write_text("\n".join(md), encoding="utf-8")
    (out / "online.json").write_text(json.dumps(results, indent=1), encoding="utf-8")
    return [write_csv(results, out / "online.csv"), out / "online.md", out / "online.json"]


# ------------------------------------------------- docs/results.md blocks
ORDER = ("6.3", "6.4", "7.2", "7.3", "7.4", "7.5", "table-7.1", "beyond")


def _rows(raw: dict):
    results = raw.get("results") or {}
    for fig in ORDER:
        for r in results.get(fig) or []:
            if fig == "table-7.1":
                continue  # the same curve as Fig 7.5's, on the same seeds
            yield fig, r


def _thesis_fifth(fig: str, label: str) -> str:
    unit, values, _ = THESIS_ONLINE.get(fig, {}).get(label, ("", {}, ""))
    if 5 not in values:
        return "-"
    v = values[5]
    return f"{v:g}%" if unit.startswith("%") else f"{v:g} robots ({100 * v / ROBOTS:.0f}%)"


def survivors_markdown(raw: dict) -> list[str]:
    """Survivors at goal 5 (of 60: the mean and the runs' standard deviation) per curve."""
    out = ["| figure | curve | starts from | survivors at goal 5 (sd of the runs) | thesis |",
           "|---|---|---|---|---|"]
    for fig, r in _rows(raw):
        s, sd = r["survivors"][-1], r["survivors_std"][-1]
        prov = r.get("rules_provenance") or {}
        where = f"`{r.get('rules')}` ({prov.get('scenario')}"
        where += ", occlusion)" if prov.get("occlusion") else ", no occlusion)"
        learner = "" if r.get("learner") == "none" else ", learning"
        out.append(f"| {fig} | {r['label']} | {where}{learner} | {s:.2f} (sd {sd:.2f}; "
                   f"{100 * s / r['robots']:.1f}%) | {_thesis_fifth(fig, r['label'])} |")
    return out


def collided_markdown(raw: dict) -> list[str]:
    """% of each goal's survivors that had collided on the way, per curve and goal."""
    out = ["| figure | curve | goal 1 | goal 2 | goal 3 | goal 4 | goal 5 |",
           "|---|---|---|---|---|---|---|"]
    for fig, r in _rows(raw):
        cells = ["-" if v is None else f"{v:.1f}%" for v in r["colliding_pct"][:5]]
        out.append(f"| {fig} | {r['label']} | " + " | ".join(cells) + " |")
    return out


def paired_markdown(raw: dict) -> list[str]:
    """Every paired comparison at goal 5: difference ± standard error, runs better/worse."""
    out = ["| figure | curve | baseline | curve - baseline at goal 5 | runs better / worse |",
           "|---|---|---|---|---|"]
    for fig, r in _rows(raw):
        for p in r.get("paired_all") or ([r["paired"]] if r.get("paired") else []):
            se = p["se"][-1]
            out.append(f"| {fig} | {r['label']} | {p['baseline']} | {p['difference'][-1]:+.2f}"
                       f" ± {'n/a' if se is None else f'{se:.2f}'} | {p['better_runs'][-1]} / "
                       f"{p['worse_runs'][-1]} |")
    return out


def events_markdown(raw: dict) -> list[str]:
    """The learner's rules events per run: mutations drawn per block, and replies, with
    the share that changed the robot's rules."""
    names = {"drawn_rr": "robot-robot mutations", "drawn_or": "obstacle-robot mutations",
             "drawn_gr": "panics (robot-goal)", "replies": "replies received"}
    out = ["| figure | curve | " + " | ".join(names.values()) + " |",
           "|---|---|" + "---|" * len(names)]
    for fig, r in _rows(raw):
        ev = r.get("rules_events") or {}
        if not ev:
            continue
        cells = []
        for k in names:
            e = ev.get(k)
            if not e or not e["per_run"]:
                cells.append("-")
                continue
            share = ("" if e["changed_share"] is None
                     else f", {100 * e['changed_share']:.1f}% changed")
            cells.append(f"{e['per_run']:.0f}{share}")
        out.append(f"| {fig} | {r['label']} | " + " | ".join(cells) + " |")
    return out if len(out) > 2 else ["The artifact has no rules events (measured before "
                                     "the learner counted them)."]


def losses_markdown(raw: dict) -> list[str]:
    """Where the robots are lost, for Figs 6.4 and 7.2 (losses_report's table)."""
    results = raw.get("results") or {}
    rows = []
    for fig in ("6.4", "7.2"):
        rows += [{**r, "label": f"Fig {fig} {r['label']}"} for r in results.get(fig) or []]
    if not rows:
        return ["The artifact has no Fig 6.4 / 7.2 curves."]
    return losses_report.loss_markdown(rows)[:-1]
