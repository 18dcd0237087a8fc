"""The worlds of bench engine's scale rows: a hexagonal lattice of n robots on a field
that holds it."""

from __future__ import annotations

import numpy as np


def lattice(n: int, spacing: float, rng: np.random.Generator) -> np.ndarray:
    """``(n, 2)`` points of a hexagonal lattice, jittered by 2% of the spacing."""
    side = int(np.ceil(np.sqrt(n * 2 / np.sqrt(3)))) + 1
    ii, jj = np.meshgrid(np.arange(side), np.arange(side))
    x = (ii + 0.5 * (jj % 2)) * spacing
    y = jj * spacing * np.sqrt(3) / 2
    pts = np.stack([x.ravel(), y.ravel()], axis=1)[:n]
    return pts + rng.normal(scale=0.02 * spacing, size=pts.shape) + spacing


def scale_world(n: int, world_steps: int):
    """The scale rows' field: ``n`` robots and 100 obstacles on a square that holds their
    lattice; ``world_steps`` well past the window, so it never ends while it is timed."""
    from world import scenario

    side = 50.0 * np.sqrt(n * np.sqrt(3) / 2) + 200.0
    return scenario.load("field", robots_count=n, obstacles_count=100, world_width=side,
                         world_height=side, robots_start_radius=0.5, obstacles_keep_out=0.0,
                         world_steps=world_steps)
