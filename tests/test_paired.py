"""Paired comparisons on shared seeds: the offline LJ - Newtonian differences per cell, and
the online sweep's curve selection and learner settings."""

from __future__ import annotations

import numpy as np
import pytest

from daedalus.cli.errors import UserError
from daedalus.cli.experiment_online import learner_settings
from observer.experiments.offline import PAIRED_METRICS, paired_differences
from observer.experiments.online import FIGURES, PAIRS, figure_curves


def _row(law, robots, values, safety=False):
    return {"law": law, "safety_zone": safety, "robots": robots, "obstacles": 20,
            "runs_values": {m: list(values) for m in PAIRED_METRICS}}


def test_offline_pairs_are_per_run_differences_with_their_standard_error():
    lj, nt = [90.0, 80.0, 100.0, 70.0], [50.0, 60.0, 40.0, 70.0]
    rows = [_row("lj", 20, lj), _row("newtonian", 20, nt), _row("lj", 40, lj)]
    pairs = paired_differences(rows)
    assert len(pairs) == 1  # the 40-robot cell has no Newtonian partner
    d = np.subtract(lj, nt)
    p = pairs[0]
    assert (p["robots"], p["law"], p["baseline"]) == (20, "lj", "newtonian")
    assert p["reachability_difference"] == pytest.approx(d.mean())
    assert p["reachability_se"] == pytest.approx(d.std(ddof=1) / 2.0)
    # the mean of differences, not the difference of means of unpaired runs: reordering
    # one side's runs changes the standard error
    shuffled = paired_differences([_row("lj", 20, lj), _row("newtonian", 20, nt[::-1])])
    assert shuffled[0]["reachability_se"] != pytest.approx(p["reachability_se"])


def test_sweep_curves_take_the_settings_and_only_the_pair():
    curves = figure_curves("7.2", {"patience": 10}, only_paired=True)
    assert sorted(c.label for c in curves) == sorted(PAIRS["7.2"][0])
    for c in curves:
        cfg = c.learner_config()
        assert (cfg is None) == (c.learner == "none")
        if cfg is not None:
            assert cfg.patience == 10
    assert len(figure_curves("7.2")) == len(FIGURES["7.2"])
    with pytest.raises(ValueError, match="patience"):
        figure_curves("7.2", {"patience": 0})


def test_learner_settings_parse_values_and_refuse_bad_pairs():
    assert learner_settings(["patience=10", "mutation=range", "mutate_received=true",
                             "left_behind_cost=0.5"]) == {
        "patience": 10, "mutation": "range", "mutate_received": True,
        "left_behind_cost": 0.5}
    for bad in ("patience", "=3", "patience="):
        with pytest.raises(UserError, match="KEY=VALUE"):
            learner_settings([bad])
