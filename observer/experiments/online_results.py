"""docs/results.md's Chapter 6-7 tables, generated from ``experiment online``'s artifact.

Three blocks (``daedalus tables``): the survivors at the fifth goal of every curve beside
the thesis; the share of the survivors that had collided, per goal, beside the thesis'
"the collision rates were not affected" (seed line 1191); every paired comparison at the
fifth goal. Plus, when the artifact has them, the learner's rules events per run.
"""

from __future__ import annotations

from observer.experiments.losses_report import loss_markdown
from observer.thesis_online import ROBOTS, THESIS_ONLINE

ORDER = ("6.3", "6.4", "7.2", "7.3", "7.4", "7.5", "table-7.1", "beyond")


def _rows(raw: dict):
    results = raw.get("results") or {}
    for fig in ORDER:
        for r in results.get(fig) or []:
            if fig == "table-7.1":
                continue  # the same curve as Fig 7.5's, on the same seeds
            yield fig, r


def _thesis(fig: str, label: str) -> str:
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
                   f"{100 * s / r['robots']:.1f}%) | {_thesis(fig, r['label'])} |")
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
    return loss_markdown(rows)[:-1] if rows else ["The artifact has no Fig 6.4 / 7.2 curves."]
