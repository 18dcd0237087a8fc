"""The rooms experiment's report: its tables (``rooms.md``, the README's and
results.md's block: markdown from its rows, read back from an artifact as well as from a
fresh run, and the files a run writes, ``rooms.md`` and ``rooms.csv``) and its picture.

The picture: for each curve, environment ``seed`` is run again with its positions kept
every ``every`` ticks (the same run as in the table: same seed, same curve); the panel
shows the walls and obstacles at their true size, each robot's path (thin green), its
pose at 1/3 and 2/3 of the run (small dots) and at the end (black: at the goal, grey:
elsewhere), and the goal with its radius.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np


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


def plot_runs(curves, seed: int, out: Path, steps: int | None = None,
              robots: int | None = None, scenario_name: str = "rooms",
              every: int = 10) -> Path:
    """One panel per curve (stacked), saved as PNG to ``out``; returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    # The tables above are read by `daedalus tables` and the CLI's parser, which must
    # not load the engine to format a row: the drawing's imports are its own.
    from observer.batch import env_seeds  # lazy: the engine, for drawing only
    from observer.experiments.rooms import run_curve, setup  # lazy: the engine, as above
    from observer.report import _wall_patches  # lazy: matplotlib's helpers, as above
    from world.generator import generate  # lazy: the engine, as above

    env = env_seeds(seed, 1)
    fig, axes = plt.subplots(len(curves), 1, figsize=(9.0, 3.9 * len(curves)), squeeze=False)
    for ax, curve in zip(axes[:, 0], curves):
        sc, _ = setup(curve, scenario_name, steps, robots)
        lay = generate(sc, int(env[0]))
        res = run_curve((curve, env, steps, robots, scenario_name, every))
        ax.add_collection(PatchCollection(_wall_patches(lay.walls, lay.wall_radius),
                                          facecolor="#505050", edgecolor="none"))
        ax.add_collection(PatchCollection([Circle(c, r) for c, r in
                                           zip(lay.obstacles[:, :2], lay.radii)],
                                          facecolor="#b0b0b0", edgecolor="none"))
        g = lay.goals[0, :2]
        ax.add_patch(Circle(g, sc.goal_radius, fill=False, ec="#1f77b4", ls="--"))
        ax.plot(*g, "s", color="#1f77b4")
        pos = res["positions"]  # (T, 1, N, 2)
        if pos is not None:
            track = np.concatenate([lay.start[None, :, :2], pos[:, 0]], axis=0)  # (T+1, N, 2)
            segs = np.stack([track[:-1], track[1:]], axis=2).transpose(1, 0, 2, 3)
            ax.add_collection(LineCollection(segs.reshape(-1, 2, 2), colors="#2ca02c",
                                             linewidths=0.3, alpha=0.5))
            for frac in (1 / 3, 2 / 3):
                k = max(0, int(frac * len(track)) - 1)
                ax.plot(track[k, :, 0], track[k, :, 1], ".", ms=2, color="#2ca02c")
            end = track[-1]
            near = np.linalg.norm(end - g, axis=1) <= sc.goal_radius
            ax.plot(end[~near, 0], end[~near, 1], "o", ms=2.5, color="0.45")
            ax.plot(end[near, 0], end[near, 1], "o", ms=2.5, color="black")
        ax.set(xlim=(-20, sc.world_width + 20), ylim=(-20, sc.world_height + 20),
               aspect="equal", title=f"{curve.label}: {int(res['survivors'][0])} of "
               f"{res['robots']} at the goal after {res['steps']} steps (seed {env[0]})")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
