"""``run_curve_distributed``: a curve through real processes returns what the batch
engine's ``run_curve`` returns, tick counts (from the worlds' stats) included."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from daedalus.online_distributed import run_curve_distributed
from observer.batch import env_seeds
from observer.experiments.online import FIGURES, run_curve

pytestmark = pytest.mark.integration


def _task(**learner_options):
    curve = replace(FIGURES["6.3"][0], learner_options=learner_options)
    return (curve, env_seeds(1, 2), 400, 3)


def test_a_curve_through_processes_equals_the_batch_engine_ticks_included():
    """Fig 6.3's curve, 3 robots, 400 steps per stage, two runs of different lengths:
    each run's own count comes back, and so does the count of rule exchanges (it
    caught the tick-0 perception that an agent dropped before its join reply was
    adopted: docs/distributed.md, "The first tick")."""
    task = _task()
    batch = run_curve(task)
    dist = run_curve_distributed(task)
    per_run = dist["ticks_per_run"]
    assert len(per_run) == 2 and per_run[0] != per_run[1], "runs of one length prove little"
    assert dist["ticks"] == batch["ticks"] == max(per_run)  # the longest, as the lockstep batch
    for key in ("survivors", "damaged", "by_rate", "by_group"):
        assert np.array_equal(dist[key], batch[key]), key
    assert dist["survivors"][:, 0].sum() > 0, "nobody reached a goal: the test proves little"
    assert batch["exchanges"] > 0, "no exchange: the learner idled"
    for key in ("label", "exchanges", "robots"):
        assert dist[key] == batch[key], key

