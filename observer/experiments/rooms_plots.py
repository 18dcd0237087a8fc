"""Pictures of the rooms experiment: one run per curve, trajectories and final poses.

For each curve, environment ``seed`` is run again with its positions kept every
``every`` ticks (the same run as in the table: same seed, same curve); the panel shows
the walls and obstacles at their true size, each robot's path (thin green), its pose
at 1/3 and 2/3 of the run (small dots) and at the end (black: at the goal, grey:
elsewhere), and the goal with its radius.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from observer.batch import env_seeds
from observer.experiments.rooms import run_curve, setup
from observer.report import _wall_patches
from world.generator import generate


def _layout(sc, seed: int):
    return generate(sc, int(seed))


def plot_runs(curves, seed: int, out: Path, steps: int | None = None,
              robots: int | None = None, scenario_name: str = "rooms",
              every: int = 10) -> Path:
    """One panel per curve (stacked), saved as PNG to ``out``; returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    env = env_seeds(seed, 1)
    fig, axes = plt.subplots(len(curves), 1, figsize=(9.0, 3.9 * len(curves)), squeeze=False)
    for ax, curve in zip(axes[:, 0], curves):
        sc, _ = setup(curve, scenario_name, steps, robots)
        lay = _layout(sc, env[0])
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
