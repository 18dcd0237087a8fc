"""The thesis' headlines under each reading of its text, from the artifacts.

Inputs are artifacts (``daedalus.artifacts`` documents) already measured: the Chapter 5
grid and the Chapter 6-7 set of each reading, and Fig 7.2's paired runs of every
sensitivity setting. Nothing is run here. Every value carries its standard error:
paired (sample sd of per-run differences / sqrt(runs)) where both curves ran on the
same seeds and kept their per-run survivors (the experiment layer's ``paired``), else
the unpaired one, and the entry says which. Survivors are robots of 60 at the fifth goal.
"""

from __future__ import annotations

import math

import numpy as np

from observer.experiments.layer import paired
from observer.thesis_online import THESIS_ONLINE

GOAL = 5  # the last goal: the figures' end points
HOMOGENEOUS = ("1%", "3%", "5%", "7%", "9%")


def _curve(online: dict, figure: str, label: str) -> dict | None:
    for row in online["results"].get(figure, []):
        if row["label"] == label:
            return row
    return None


def _mean_se(row: dict) -> tuple[float, float]:
    """Survivors at the last goal and the standard error of that mean."""
    mean = float(row["survivors"][GOAL - 1])
    sd = float(row["survivors_std"][GOAL - 1])
    n = int(row["runs"])
    return mean, sd / math.sqrt(n) if n > 1 else float("nan")


def difference(online: dict, fig_a: str, a: str, fig_b: str, b: str) -> dict | None:
    """Survivors of curve ``a`` minus curve ``b`` at the last goal: paired when both have
    per-run survivors on the same seeds, else unpaired (means, root-sum-square SEs)."""
    ra, rb = _curve(online, fig_a, a), _curve(online, fig_b, b)
    if ra is None or rb is None:
        return None
    if "survivors_runs" in ra and "survivors_runs" in rb:
        da = np.asarray(ra["survivors_runs"], np.float64)[:, GOAL - 1]
        db = np.asarray(rb["survivors_runs"], np.float64)[:, GOAL - 1]
        if da.shape == db.shape and da.size > 1:
            return {**paired(da, db), "paired": True, "runs": int(da.size)}
    (ma, sa), (mb, sb) = _mean_se(ra), _mean_se(rb)
    return {"difference": ma - mb, "se": math.hypot(sa, sb), "paired": False,
            "runs": int(min(ra["runs"], rb["runs"]))}


def _survivors(online: dict, figure: str, label: str) -> dict | None:
    row = _curve(online, figure, label)
    if row is None:
        return None
    mean, se = _mean_se(row)
    return {"survivors": mean, "se": se, "pct": 100.0 * mean / row["robots"]}


def offline_headlines(offline: dict) -> dict:
    """Chapter 5: LJ reachability over the grid, Newtonian reachability above 40 robots
    (no safety zone; SE = sd / sqrt(runs) of a cell)."""
    rows = [r for r in offline["rows"] if not r["safety_zone"]]
    lj = [r for r in rows if r["law"] == "lj"]
    newt = [r for r in rows if r["law"] == "newtonian" and r["robots"] > 40]
    worst = min(lj, key=lambda r: r["reachability"])
    best_newt = max(newt, key=lambda r: r["reachability"])

    def cell(r):
        return {"robots": r["robots"], "obstacles": r["obstacles"],
                "reachability": r["reachability"],
                "se": r["reachability_std"] / math.sqrt(r["runs"])}

    return {
        "lj_cells": len(lj), "lj_cells_at_95": sum(r["reachability"] >= 95.0 for r in lj),
        "lj_worst": cell(worst),
        "newtonian_above_40_best": cell(best_newt),
        "newtonian_above_40_worst": cell(min(newt, key=lambda r: r["reachability"])),
    }


def online_headlines(online: dict) -> dict:
    """Chapters 6-7: Fig 6.4's three curves, Fig 7.2's gain, Fig 7.3's best rate, and
    extended against plain heterogeneous rates."""
    homog = {r: _survivors(online, "7.3", f"homogeneous {r}") for r in HOMOGENEOUS}
    homog = {r: v for r, v in homog.items() if v is not None}
    best = max(homog, key=lambda r: homog[r]["survivors"]) if homog else None
    return {
        "fig_6_4": {label: _survivors(online, "6.4", label)
                    for label in THESIS_ONLINE["6.4"]},
        "fig_7_2_gain": difference(online, "7.2", "DAEDALUS small/large 5%",
                                   "7.2", "NO DAEDALUS small/large"),
        "fig_7_3": homog, "fig_7_3_best": best,
        "extended_minus_heterogeneous": difference(online, "7.5", "extended heterogeneous",
                                                   "7.4", "heterogeneous"),
    }


def readings(columns: dict[str, tuple[dict | None, dict | None]],
             fig72: dict[str, dict]) -> dict:
    """``columns``: reading name -> (offline raw, online raw) (either may be None);
    ``fig72``: sensitivity setting name -> the raw of its Fig 7.2 ``--only-paired`` run."""
    out = {"columns": {}, "fig_7_2": {}}
    for name, (off, on) in columns.items():
        out["columns"][name] = {
            "offline": offline_headlines(off) if off is not None else None,
            "online": online_headlines(on) if on is not None else None,
        }
    for name, on in fig72.items():
        out["fig_7_2"][name] = difference(on, "7.2", "DAEDALUS small/large 5%",
                                          "7.2", "NO DAEDALUS small/large")
    return out


def sweep_choice(points: list[tuple[float, dict | None]], current: float,
                 integer: bool = False) -> dict:
    """The sweep rule of docs/physics.md on ``points`` = [(value, paired gain)] in
    increasing value (a gain: ``difference``'s dict, or None if not measured).

    Neighbours agree when their gains differ by less than the smaller of their two
    standard errors; the insensitive range is the longest run of pairwise agreeing
    neighbours (a tie: the run holding ``current``, else the lower one); the default
    is the arithmetic middle of its ends (rounded down for an ``integer``). No
    agreeing neighbours: no range, the default stays ``current``."""
    pts = [(x, g) for x, g in points if g is not None]
    agree = [abs(a[1]["difference"] - b[1]["difference"])
             < min(a[1]["se"], b[1]["se"]) for a, b in zip(pts, pts[1:])]
    runs, start = [], None
    for k, ok in enumerate(agree + [False]):
        if ok and start is None:
            start = k
        elif not ok and start is not None:
            runs.append((start, k))  # points start..k agree pairwise
            start = None
    if not runs:
        return {"range": None, "default": current, "agree": agree,
                "values": [x for x, _ in pts]}
    longest = max(k - j for j, k in runs)
    best = [r for r in runs if r[1] - r[0] == longest]
    holding = [r for r in best if pts[r[0]][0] <= current <= pts[r[1]][0]]
    j, k = (holding or best)[0]
    lo, hi = pts[j][0], pts[k][0]
    mid = (lo + hi) / 2.0
    return {"range": [lo, hi], "default": int(mid) if integer else mid, "agree": agree,
            "values": [x for x, _ in pts]}


def _pm(v: float, se: float, digits: int = 1) -> str:
    return f"{v:.{digits}f} ± {se:.{digits}f}"


def markdown(doc: dict) -> str:
    """The readings table (one column per reading, one row per headline) and the Fig 7.2
    sensitivity table, as Markdown."""
    cols = list(doc["columns"])
    head = "| thesis headline | " + " | ".join(cols) + " |"
    lines = [head, "|---|" + "---|" * len(cols)]

    def row(title: str, fn) -> None:
        cells = []
        for c in cols:
            try:
                cells.append(fn(doc["columns"][c]))
            except (KeyError, TypeError):
                cells.append("not measured")
        lines.append(f"| {title} | " + " | ".join(cells) + " |")

    def lj(c):
        o = c["offline"]
        w = o["lj_worst"]
        return (f"{o['lj_cells_at_95']} of {o['lj_cells']} cells >= 95%; worst "
                f"{_pm(w['reachability'], w['se'])}% ({w['robots']} robots, "
                f"{w['obstacles']} obstacles)")

    def newt(c):
        o = c["offline"]
        lo, hi = o["newtonian_above_40_worst"], o["newtonian_above_40_best"]
        return (f"{_pm(lo['reachability'], lo['se'])}% to {_pm(hi['reachability'], hi['se'])}%")

    def f64(c):
        f = c["online"]["fig_6_4"]
        return "; ".join(f"{k}: {_pm(v['survivors'], v['se'])}" for k, v in f.items())

    def gain(c):
        g = c["online"]["fig_7_2_gain"]
        kind = "paired" if g["paired"] else "unpaired"
        return f"{g['difference']:+.1f} ± {g['se']:.1f} ({kind})"

    def f73(c):
        o = c["online"]
        h = o["fig_7_3"]
        return f"best {o['fig_7_3_best']}: " + ", ".join(
            f"{k} {_pm(v['survivors'], v['se'])}" for k, v in h.items())

    def ext(c):
        g = c["online"]["extended_minus_heterogeneous"]
        kind = "paired" if g["paired"] else "unpaired"
        return f"{g['difference']:+.1f} ± {g['se']:.1f} ({kind})"

    row("LJ reaches >= 95% everywhere (Ch. 5, no safety zone)", lj)
    row("Newtonian 0% above 40 robots (reachability, 60-100 robots)", newt)
    row("Fig 6.4: offline 78% > survival 63% > collisions 48% (survivors of 60)", f64)
    row("Fig 7.2: DAEDALUS - NO DAEDALUS (thesis 61.6% vs 41.6%; survivors)", gain)
    row("Fig 7.3: 5% and 7% best among homogeneous rates (survivors)", f73)
    row("Fig 7.5 >= 7.4: extended - plain heterogeneous (survivors)", ext)
    out = ["\n".join(lines), ""]
    if doc["fig_7_2"]:
        out += ["| Fig 7.2 setting | DAEDALUS - NO DAEDALUS at goal 5 | runs better / worse |",
                "|---|---|---|"]
        for name, g in doc["fig_7_2"].items():
            if g is None:
                out.append(f"| {name} | not measured | |")
                continue
            out.append(f"| {name} | {g['difference']:+.2f} ± {g['se']:.2f} | "
                       f"{g.get('better_runs', '-')} / {g.get('worse_runs', '-')} |")
        out.append("")
    for name, c in doc.get("sweeps", {}).items():
        rng = ("no two neighbouring values agree: no insensitive range, the default "
               f"stays {c['default']:g}" if c["range"] is None else
               f"insensitive range {c['range'][0]:g}-{c['range'][1]:g}, default "
               f"{c['default']:g}")
        pairs = ", ".join(f"{a:g}~{b:g} {'agree' if ok else 'differ'}" for a, b, ok in
                          zip(c["values"], c["values"][1:], c["agree"]))
        out.append(f"- Sweep rule (docs/physics.md), {name}: {rng} ({pairs}).")
    if doc.get("sweeps"):
        out.append("")
    return "\n".join(out)
