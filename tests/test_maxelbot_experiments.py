"""Chapter 8 experiments on the emulated Maxelbot: formations, the AP-lite reflex, outputs."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from daedalus.cli import experiment_maxelbot
from firmware_bridge.aplite import APLiteParams
from observer.experiments.maxelbot import (
    FormationConfig,
    halt_rates,
    run_formations,
    run_reflex,
)

# Bound on a settled follower's error. Along-track lag: the follower needs v = 2 F % power
# (Fig 8.5, FR = 0.5) to match the leader's 50 %, so k * lag = 25 - goal_force = 5 ->
# lag = 2 cm (6 cm for the outer slot in the turn, which needs 70 %). Fix noise: 2 cm
# per axis plus 2 degrees of heading on an 85 cm slot arm (3 cm): 3 sigma about 11 cm.
# Lag + 3 sigma < 15 cm.
BOUND_CM = 15.0


@pytest.fixture(scope="module")
def formations():
    return run_formations(runs=2, seed=1, steps=250)


def test_formations_converge(formations):
    cfg = FormationConfig()
    for name in ("triangular", "linear"):
        err = formations[name]["error"]
        assert err.shape == (2, 2, 250)
        for row in formations[name]["summary"]:
            assert row["settled_runs"] == 2, (name, row)
            assert row["settle_s_max"] < 5.0, (name, row)
            assert row["final_cm"] < BOUND_CM and row["mean_cm"] < cfg.settle_cm, (name, row)
            assert row["final_cm"] < row["initial_cm"] / 2, (name, row)
            assert row["x_mean_cm"] < 0  # a spring follower lags a little behind its slot
        assert err[:, :, 100:].max() < 2 * BOUND_CM  # no blow-up after settling


def test_formations_deterministic_per_seed(formations):
    again = run_formations(runs=1, seed=1, steps=60, formations=("linear",))
    assert np.array_equal(again["linear"]["xy"][0], formations["linear"]["xy"][0, :, :60])
    other = run_formations(runs=1, seed=2, steps=60, formations=("linear",))
    assert not np.array_equal(other["linear"]["xy"], again["linear"]["xy"])


@pytest.fixture(scope="module")
def reflex():
    return run_reflex(seed=1)


@pytest.mark.parametrize("side", ["right", "left"])
def test_side_obstacle_slows_the_far_motor_and_turns_away(reflex, side):
    c, ch = reflex[side], reflex[side]["checks"]
    assert ch["cruise_70"] and ch["motor_drops"] and ch["turns_away"] and ch["no_contact"], ch
    sensor, slow, fast = (0, 0, 1) if side == "right" else (3, 1, 0)
    seen = c["raw"][:, sensor] > 30
    assert seen.any()
    assert c["powers"][seen, slow].max() < 70 and (c["powers"][seen, fast] == 70).all()
    heading = np.degrees(c["pose"][-1, 2])  # + = left: a right obstacle turns it left
    assert heading > 10 if side == "right" else heading < -10


def test_obstacle_ahead_halts_with_both_middle_sensors_high(reflex):
    c, ch = reflex["ahead"], reflex["ahead"]["checks"]
    assert ch["ok"] and ch["halts"] and ch["high_at_halt"], ch
    assert (c["raw"][-1, [1, 2]] > 30).all() and (c["powers"][-20:] == 0).all()
    assert abs(ch["final_heading_deg"]) < 5


def test_wall_halts_when_symmetric_and_never_hits_it():
    for rule in (APLiteParams(), APLiteParams(stop_when_fx_negative=True)):
        ch = run_reflex(seed=1, noise=0.0, params=rule, cases=("wall",))["wall"]["checks"]
        assert ch["halts"] and ch["high_at_halt"] and ch["no_contact"], ch
    for seed in (1, 2, 3):  # with noise the balance breaks: it turns away along the wall
        noisy = run_reflex(seed=seed, noise=2.0, cases=("wall",))["wall"]["checks"]
        assert noisy["no_contact"] and not noisy["halts"], noisy
        assert abs(noisy["final_heading_deg"]) > 45, noisy


def test_cli_quick_writes_pngs_csv_and_markdown(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    experiment_maxelbot.add_parser(parser.add_subparsers())
    args = parser.parse_args(["maxelbot", "--quick", "--json", "--out", str(tmp_path / "m")])
    assert args.func(args) == 0
    result = json.loads(capsys.readouterr().out)
    names = {p.split("/")[-1] for p in result["files"]}
    assert names == {"fig-8.9-triangular.png", "fig-8.11-linear.png",
                     "fig-8.12-8.17-reflex.png", "maxelbot.csv", "maxelbot.md"}
    for png in ("fig-8.9-triangular.png", "fig-8.11-linear.png", "fig-8.12-8.17-reflex.png"):
        data = (tmp_path / "m" / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    md = (tmp_path / "m" / "maxelbot.md").read_text()
    assert "| triangular | F1 (left) |" in md and "| right | 8.12, 8.15 | yes |" in md
    assert "no number" in md  # the thesis states no follower errors
    assert len((tmp_path / "m" / "maxelbot.csv").read_text().splitlines()) > 50
    assert set(result["formations"]) == {"triangular", "linear"}
    assert result["reflex"]["right"]["ok"] and result["reflex"]["ahead"]["ok"]


def test_halt_rates_count_each_seeds_reflex_run_with_a_binomial_se():
    rows = halt_rates(seeds=3, seed=2, noises=(1.0,))
    assert [(r["case"], r["rule"]) for r in rows] == [
        ("ahead", "Fig 8.5"), ("wall", "Fig 8.5"), ("ahead", "net force < 0"),
        ("wall", "net force < 0")]
    for r in rows:
        p = APLiteParams(stop_when_fx_negative=r["rule"] == "net force < 0")
        halts = [run_reflex(2 + s, noise=1.0, params=p, cases=(r["case"],))[r["case"]]
                 ["checks"]["halts"] for s in range(3)]
        assert r["halted"] == sum(halts) and r["runs"] == 3
        q = sum(halts) / 3
        assert r["halt_rate"] == pytest.approx(q)
        assert r["halt_se"] == pytest.approx(np.sqrt(q * (1 - q) / 3))
