"""PNG pictures of offline evolution: fitness per generation, force laws against distance.

matplotlib with the non-interactive Agg backend (no screen needed). Every function
writes one file and returns its path.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agents import laws
from agents.law_registry import law_id as _law_id
from agents.law_registry import spec_for


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_fitness(history: list[dict], path: Path, title: str = "") -> Path:
    """Best, mean and best-so-far penalty per generation (lower is better)."""
    plt = _plt()
    gen = [h["generation"] for h in history]
    fig, ax = plt.subplots(figsize=(7, 4), dpi=120)
    ax.plot(gen, [h["mean"] for h in history], color="0.6", label="population mean")
    ax.plot(gen, [h["best_so_far"] for h in history], color="tab:red", ls="--",
            label="best so far")
    # Drawn last as dots: with elitism it coincides with the best so far.
    ax.plot(gen, [h["best"] for h in history], color="tab:blue", marker=".", ls="none",
            label="generation best")
    ax.set_xlabel("generation")
    ax.set_ylabel("penalty (lower is better)")
    ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    probes = [(h["generation"], 100.0 * h["best_reached"]) for h in history
              if h.get("best_reached") not in (None, "")]
    if probes:  # the task's own measure, on held-out environments (observer.evolution)
        ax2 = ax.twinx()
        ax2.plot(*zip(*probes), color="tab:green", marker="o", label="best set: % at the goal")
        ax2.set_ylabel("% of robots at the (last) goal, held-out")
        ax2.set_ylim(0, 100)
        ax2.legend(loc="center right")
    ax.legend()
    ax.set_title(title or "offline evolution")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def force_curves(law: str, genome: np.ndarray, desired: float = 50.0, radius: float = 10.0,
                 margin: float = 20.0, safety_zone: bool = False) -> dict[str, tuple]:
    """Force magnitude (positive = repulsive) against distance for the three interactions.

    Returns ``{name: (r (K,), F (K,), x-label)}``; r in world units (robot-robot and
    goal: centre distance; obstacle: distance from the obstacle's centre).
    """
    law_id = _law_id(law)  # a built-in or a registered law (agents.law_registry)
    g = np.asarray(genome, dtype=np.float64)
    r_rr = np.linspace(0.35 * desired, 2.0 * desired, 400)
    r_or = np.linspace(radius * 0.5, radius + margin + 10.0, 400)
    r_gr = np.linspace(0.35 * desired, 12.0 * desired, 400)
    inner = radius + 10.0 if safety_zone else 0.0
    return {
        "robot-robot": (r_rr, laws.robot_robot(law_id, g, r_rr, desired), "distance to robot"),
        "obstacle-robot": (r_or, laws.obstacle_robot(law_id, g, r_or, radius + margin, inner),
                           "distance to obstacle centre"),
        "goal-robot": (r_gr, laws.goal_robot(law_id, g, r_gr, desired), "distance to goal"),
    }


def plot_force_laws(law: str, genome: np.ndarray, path: Path, desired: float = 50.0,
                    radius: float = 10.0, title: str = "") -> Path:
    """Three panels like Figs 4.8-4.13: each interaction's force against distance."""
    plt = _plt()
    curves = force_curves(law, genome, desired, radius)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), dpi=120)
    for ax, (name, (r, f, xlabel)) in zip(axes, curves.items()):
        ax.plot(r, f, color="tab:blue")
        ax.axhline(0.0, color="0.5", lw=0.8)
        if name == "robot-robot":
            ax.axvline(desired, color="tab:green", ls=":", label=f"R = {desired:g}")
            ax.legend(loc="upper right")
        if name == "obstacle-robot":
            ax.axvline(radius, color="tab:red", ls=":", label=f"Ro = {radius:g}")
            ax.legend(loc="upper right")
        ax.set_title(name)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("force (+ repulsive)")
        ax.grid(True, alpha=0.3)
    spec = spec_for(law)
    text = ", ".join(f"{n}={v:.3g}" for n, v in zip(spec.names, genome))
    fig.suptitle(title or f"{law} force law", fontsize=11)
    fig.text(0.5, 0.01, text, ha="center", fontsize=7, color="0.3")
    fig.tight_layout(rect=(0, 0.05, 1, 0.95))
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
