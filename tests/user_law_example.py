"""A user's force law importable by path (``user_law_example:CUBIC``), for the tests.

``F = a (D - r)^3 / D^2``, clamped to ``±fmax``: soft near the desired distance D,
stiff far from it. Genome per block ``[a, fmax]``, then ``fr``: 7 alleles.
"""

from __future__ import annotations

import numpy as np

from agents.law_registry import ForceLaw


def cubic(genome: np.ndarray, base: int, r: np.ndarray, desired: np.ndarray) -> np.ndarray:
    """Signed magnitude ``(...)`` (positive = repulsive) of the block at ``base``."""
    a, fmax = genome[..., base], genome[..., base + 1]
    x = desired - r
    f = a * x * x * x / (desired * desired)
    return np.minimum(np.maximum(f, -fmax), fmax)


CUBIC = ForceLaw("cubic", (("a", 0.01, 2.0), ("fmax", 0.5, 5.0)), cubic,
                 default_rules=np.array([0.5, 2.0, 1.0, 5.0, 0.5, 1.0, 0.1]))
NOT_A_LAW = 42
