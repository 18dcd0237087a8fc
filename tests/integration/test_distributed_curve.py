"""``run_curve_distributed``: a curve through real processes returns what the batch
engine's ``run_curve`` returns, tick counts (from the worlds' stats) included."""

from __future__ import annotations

import numpy as np
import pytest

from daedalus.online_distributed import run_curve_distributed
from observer.batch import env_seeds
from observer.experiments.online import FIGURES, run_curve

pytestmark = pytest.mark.integration


def test_a_curve_through_processes_equals_the_batch_engine_ticks_included():
    """Fig 6.3's curve, 3 robots, 400 steps per stage, two runs: one closes two stages
    (800 ticks), the other ends at the first goal (400)."""
    task = (FIGURES["6.3"][0], env_seeds(1, 2), 400, 3)
    batch = run_curve(task)
    dist = run_curve_distributed(task)
    assert dist["ticks_per_run"] == [800, 400]
    assert dist["ticks"] == batch["ticks"] == 800  # the longest run, as the lockstep batch
    for key in ("survivors", "damaged", "by_rate", "by_group"):
        assert np.array_equal(dist[key], batch[key]), key
    assert dist["survivors"][:, 0].sum() > 0, "nobody reached a goal: the test proves little"
    for key in ("label", "exchanges", "robots"):
        assert dist[key] == batch[key], key
