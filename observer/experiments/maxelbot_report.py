"""Chapter 8's experiments in emulation, written out: the pictures of Figs 8.9 / 8.11 and
8.12-8.17, ``maxelbot.md`` (ours beside what the thesis says) and ``maxelbot.csv``."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from firmware_bridge import gp2d12
from observer.experiments.maxelbot import (
    FIGURES,
    FOLLOWER_NAMES,
    SLOTS_CM,
    FormationConfig,
    halt_rates,
    run_formations,
    run_reflex,
    slot_world,
)

COLORS, SENSOR_COLORS = ("tab:blue", "tab:orange"), ("tab:red", "tab:orange", "tab:green", "C0")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _style(ax, title: str, size: int = 9, **legend) -> None:
    ax.set_title(title, fontsize=size)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, **legend)


def _save(fig, path) -> Path:
    fig.tight_layout()
    fig.savefig(path)
    _plt().close(fig)
    return Path(path)


def plot_formation(name: str, res: dict, cfg: FormationConfig, path: Path) -> Path:
    """Fig 8.9 / 8.11: follower error over time (mean, min-max over runs), components, paths."""
    plt = _plt()
    f = res[name]
    t, err, xy, runs = f["t"], f["error"], f["xy"], f["error"].shape[0]
    fig = plt.figure(figsize=(13, 6.5), dpi=110)
    gs = fig.add_gridspec(2, 2, width_ratios=(1.7, 1))
    ax0, ax1, ax2 = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[1, 0]), fig.add_subplot(gs[:, 1])
    for ax in (ax0, ax1):
        if cfg.straight_s < t[-1]:
            ax.axvspan(cfg.straight_s, min(t[-1], cfg.straight_s + cfg.turn_s), color="0.92",
                       zorder=0, label="leader turning")
    for i, label in enumerate(FOLLOWER_NAMES[name]):
        e = err[:, i]
        ax0.fill_between(t, e.min(0), e.max(0), color=COLORS[i], alpha=0.2, lw=0)
        ax0.plot(t, e.mean(0), color=COLORS[i], label=f"{label}: mean, min-max band")
        ax1.plot(t, xy[:, i, :, 0].mean(0), color=COLORS[i], label=f"{label} x (along)")
        ax1.plot(t, xy[:, i, :, 1].mean(0), color=COLORS[i], ls="--", label=f"{label} y (across)")
    ax0.axhline(cfg.settle_cm, color="0.4", ls=":", lw=1, label=f"settled: {cfg.settle_cm:g} cm")
    ax0.set(ylim=(0, min(40.0, float(err.max()) * 1.05)), xlim=(t[0], t[-1]),
            ylabel="distance from slot (cm)")
    _style(ax0, f"Fig {FIGURES[name]} (emulated): {name} formation, {runs} runs", 11,
           ncol=2, loc="upper right")
    ax1.axhline(0, color="0.3", lw=0.8)
    ax1.set(ylim=(-15, 15), xlim=(t[0], t[-1]), xlabel="time (s)",
            ylabel="follower - slot, leader frame (cm)\nmean over runs")
    _style(ax1, "", ncol=2, loc="upper right")
    tr = f["trajectory"]
    for k, (label, color) in enumerate(zip(("leader", *FOLLOWER_NAMES[name]), ("k", *COLORS))):
        ax2.plot(tr[k, :, 0], tr[k, :, 1], color=color, lw=1.2, label=label)
        ax2.plot(*tr[k, 0, :2], "o", color=color, ms=4)
    for n in range(0, len(t), max(1, len(t) // 8)):  # slots at a few instants
        for off in SLOTS_CM[name]:
            ax2.plot(*slot_world(tr[0, n], off), "x", color="0.4", ms=5)
    ax2.plot([], [], "x", color="0.4", label="slots (every 1/8 run)")
    ax2.set_aspect("equal", "datalim")
    ax2.set(xlabel="x (cm)", ylabel="y (cm)")
    _style(ax2, "paths of run 0 (o: start)", 10, loc="upper left")
    return _save(fig, path)


def plot_reflex(res: dict, path: Path) -> Path:
    """Figs 8.12-8.17 from :func:`run_reflex`'s four cases: per case raw S0..S3 over the
    motor powers; the scatter plots of Figs 8.15-8.17 (all cases pooled); the paths."""
    plt = _plt()
    names = list(res)
    fig, axs = plt.subplots(3, len(names), figsize=(4.2 * len(names), 10), dpi=100)
    for j, name in enumerate(names):
        c, ch, a, b = res[name], res[name]["checks"], axs[0, j], axs[1, j]
        for s in range(4):
            a.plot(c["t"], c["raw"][:, s], color=SENSOR_COLORS[s], label=f"S{s}")
        b.plot(c["t"], c["powers"][:, 0], color="tab:purple", label="left motor")
        b.plot(c["t"], c["powers"][:, 1], color="tab:brown", ls="--", label="right motor")
        ok = "as the thesis" if ch["ok"] else "NOT as the thesis"
        if "halts" in ch and not ch["halts"]:
            ok += f": no halt, turned {ch['final_heading_deg']:.0f} deg"
        a.set(ylabel="raw GP2D12 reading (A/D)", ylim=(-10, max(250, 1.1 * c["raw"].max())))
        _style(a, f"{name} (Figs {c['figures']})\n{ok}", 10, loc="upper right")
        b.set(ylabel="motor power (%)", ylim=(-5, 80), xlabel="time (s)")
        _style(b, "", loc="upper right")
    raw, pw = (np.concatenate([res[n][k] for n in names]) for k in ("raw", "powers"))
    inches = gp2d12.raw_to_inches(raw)
    mid = np.where(np.isfinite(inches[:, 1:3]).all(1), inches[:, 1:3].mean(1), np.inf)
    for j, (d, p, title) in enumerate((
            (inches[:, 0], pw[:, 0], "Fig 8.15: S0 (right) vs left motor"),
            (inches[:, 3], pw[:, 1], "Fig 8.16: S3 (left) vs right motor"),
            (mid, pw.mean(1), "Fig 8.17: mean S1, S2 vs mean power"))):
        ax, ok = axs[2, j], np.isfinite(d)
        ax.scatter(d[ok], p[ok], s=10, alpha=0.6)
        ax.axvline(30, color="0.4", ls=":", lw=1, label="RANGE 30 in")
        ax.set(xlim=(0, 35), ylim=(-5, 80), xlabel="distance to obstacle (in)", ylabel="power (%)")
        _style(ax, f"{title}, all cases")
    ax = axs[2, 3]
    for name in names:
        c = res[name]
        (line,) = ax.plot(c["pose"][:, 0], c["pose"][:, 1], label=name)
        for x, y, r in c["obstacles"]:
            ax.add_patch(plt.Circle((x, y), r, ec=line.get_color(), fc="none", lw=1.5))
    ax.set(xlim=(-10, 200), ylim=(-110, 110), xlabel="x (cm)", ylabel="y (cm)", aspect="equal")
    _style(ax, "paths and obstacles (wall at x = 100)")
    return _save(fig, path)


THESIS_SAYS = {  # §8.4.3: the follower errors are plots only (no numbers in the text)
    ("triangular", 1): "no number (Fig 8.9 plot); more Y oscillation (blamed on hardware)",
    ("triangular", 2): "no number (Fig 8.9 plot); 'maintain their position consistently'",
    ("linear", 1): "no number (Fig 8.11 plot); mean X error smaller than F2's",
    ("linear", 2): "no number; larger mean X error (blamed on hardware / signal); Y fine",
    "right": "S0 high -> less power to the left motor, down to 0 %; turns left",
    "left": "S3 high -> less power to the right motor, down to 0 %; turns right",
    "ahead": "S1 and S2 high -> net force negative -> halt",
    "wall": "'stopping behavior when all sensors detect an obstacle in front' (Fig 8.7)",
}


def _f(v) -> str:
    if isinstance(v, bool) or v is None:
        return {True: "yes", False: "no", None: "-"}[v]
    return ("-" if math.isnan(v) else f"{v:.1f}") if isinstance(v, float) else str(v)


def _row(*cells) -> str:
    return "| " + " | ".join(_f(c) for c in cells) + " |"


def _clean(v):
    return None if isinstance(v, float) and math.isnan(v) else v


def write_results(out_dir, runs: int = 10, seed: int = 1, steps: int = 500,
                  quick: bool = False) -> dict:
    """Run both experiments and write the PNGs, ``maxelbot.csv`` and ``maxelbot.md``.

    ``quick``: 2 runs of 250 steps (25 s), 3 seeds per halting cell. Returns
    ``{"out", "files", "formations": {name: summary}, "reflex": {case: checks},
    "halt_rates": [...]}`` (JSON-ready: NaN -> None).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs, steps = (2, min(steps, 250)) if quick else (runs, steps)
    cfg = FormationConfig()
    form = run_formations(runs, seed, steps, cfg=cfg)
    reflex, halts = run_reflex(seed), halt_rates(3 if quick else 10, seed)
    files = [plot_formation(n, form, cfg, out / f"fig-{FIGURES[n]}-{n}.png") for n in SLOTS_CM]
    files.append(plot_reflex(reflex, out / "fig-8.12-8.17-reflex.png"))
    md = ["# Chapter 8 in emulation: formations and the obstacle reflex", "",
          f"Formations: {runs} runs each (seed {seed}), {steps} steps of {cfg.dt_s} s; leader "
          f"{cfg.leader_power} % for {cfg.straight_s:g} s, a left turn (R about 2.5 m) for "
          f"{cfg.turn_s:g} s, straight; fixes at {1 / (cfg.dt_s * cfg.trilat_every):g} Hz, sigma "
          f"{cfg.noise_cm:g} cm; followers capped at {cfg.maxspeed} %, start "
          f"{cfg.start_error_cm[0]:g}-{cfg.start_error_cm[1]:g} cm off the slot. Settled: the "
          f"first 1 s mean error below {cfg.settle_cm:g} cm; errors (cm) from then on, pooled; "
          "'above': % of that time over the bound. The thesis states no error numbers (Figs "
          "8.9 / 8.11 are plots, Figs 8.8 / 8.10 pictures; our slots 60 cm behind and to each "
          "side, or 60 and 120 cm behind); it states 10 runs per formation, leader at most 70 %"
          " power, followers above 70 %, outdoors on grass (ours: ideal kinematics).", "",
          _row("formation", "follower", "start", "settle s (mean / max)", "mean", "p95", "max",
               "above %", "straight / turn mean", "x mean (along)", "y sd (across)", "thesis"),
          "|---" * 12 + "|"]
    rows = [("section", "name", "item", "key", "value")]
    for name in SLOTS_CM:
        for r in form[name]["summary"]:
            label = FOLLOWER_NAMES[name][r["follower"] - 1]
            g = {k: _f(v) for k, v in r.items()}
            md.append(_row(name, label, g["initial_cm"], f"{g['settle_s_mean']} / "
                           f"{g['settle_s_max']}", g["mean_cm"], g["p95_cm"], g["max_cm"],
                           g["above_pct"], f"{g['straight_mean_cm']} / {g['turn_mean_cm']}",
                           g["x_mean_cm"], g["y_sd_cm"], THESIS_SAYS[(name, r["follower"])]))
            rows += [("formation", name, label, k, v) for k, v in r.items()]
    md += ["", "## Obstacle reflex (Figs 8.12-8.17)", "",
           "AP-lite (Fig 8.5), 2 A/D counts of noise, 20 Hz, 6 s per case. The thesis: 70 % "
           "with nothing seen, a motor at 0 % in hard turns, RANGE 30 in, raw 0..~550 (plotted"
           " + 200; ours as read), 15 minutes of outdoor data.", "",
           _row("case", "figs", "cruise 70/70", "min left %", "min right %", "final heading deg",
                "halts", "halt distance in", "min clearance cm", "as the thesis", "thesis says"),
           "|---" * 11 + "|"]
    for name, c in reflex.items():
        ch = c["checks"]
        md.append(_row(name, c["figures"], *(ch.get(k) for k in (
            "cruise_70", "min_left", "min_right", "final_heading_deg", "halts",
            "halt_distance_in", "min_clearance_cm", "ok")), THESIS_SAYS[name]))
        rows += [("reflex", name, "", k, v) for k, v in ch.items()]
    md += ["", "Halting is an unstable balance in emulation: with any left/right asymmetry the "
           "robot turns before the net force goes negative (a wall turns it away along the "
           "wall). Halted runs per stopping rule and noise (A/D counts):", "",
           _row("case", "stopping rule", "noise", "halted / runs", "contact"), "|---" * 5 + "|"]
    for h in halts:
        md.append(_row(h["case"], h["rule"], f"{h['noise']:g}", f"{h['halted']} / {h['runs']}",
                       h["contact"]))
        rows.append(("halting", h["case"], h["rule"], f"halted@noise={h['noise']:g}",
                     f"{h['halted']}/{h['runs']}"))
    (out / "maxelbot.md").write_text("\n".join(md) + "\n", encoding="utf-8")
    with open(out / "maxelbot.csv", "w", newline="", encoding="utf-8") as fh:
        csv.writer(fh).writerows(rows)
    files += [out / "maxelbot.csv", out / "maxelbot.md"]
    return {"out": str(out), "files": [str(f) for f in files],
            "formations": {n: [{k: _clean(v) for k, v in r.items()} for r in form[n]["summary"]]
                           for n in SLOTS_CM},
            "reflex": {n: {k: _clean(v) for k, v in c["checks"].items()}
                       for n, c in reflex.items()},
            "halt_rates": halts}
