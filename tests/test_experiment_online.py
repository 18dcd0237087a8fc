"""The Chapter 6-7 experiments: the quick versions write their tables, CSV and plots."""

from __future__ import annotations

import csv
import json

import pytest

from daedalus.cli.main import main
from observer.experiments.online import FIGURES


@pytest.mark.parametrize("figure", ["6.3", "7.2", "table-7.1"])
def test_quick_online_figure(figure, tmp_path, capsys):
    out = tmp_path / figure
    assert main(["experiment", "online", "--figure", figure, "--quick", "--workers", "1",
                 "--out", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["figures"] == [figure]
    md = (out / "online.md").read_text()
    assert "Table 7.1" in md if figure == "table-7.1" else "Fig" in md
    assert ") (" not in md, "a cell's two numbers in brackets read as one: see its header"
    rows = list(csv.DictReader(open(out / "online.csv")))
    assert {r["curve"] for r in rows} == {c.label for c in FIGURES[figure]}
    assert all(r["runs"] == "2" and r["robots"] == "20" for r in rows)
    assert (out / f"fig-{figure}.png").stat().st_size > 10_000
    data = json.loads((out / "online.json").read_text())[figure]
    for curve in data:
        assert len(curve["survivors"]) == 5
        assert all(0 <= s <= 20 for s in curve["survivors"])
        # survivors can only fall from goal to goal
        assert all(a >= b for a, b in zip(curve["survivors"], curve["survivors"][1:]))


def test_unknown_rules_fail_before_running(tmp_path, capsys, monkeypatch):
    from observer.experiments import online

    monkeypatch.setitem(online.FIGURES, "7.4", [online.Curve("x", rules="missing-rules")])
    assert main(["experiment", "online", "--figure", "7.4", "--quick",
                 "--out", str(tmp_path)]) == 2
    assert "missing-rules" in capsys.readouterr().err


def test_paired_difference_is_per_seed_with_its_standard_error():
    import numpy as np

    from observer.experiments.online import add_paired

    base = np.array([[10, 5], [12, 6], [8, 4], [11, 7]], float)
    curve = base + np.array([[1, 2], [0, 1], [2, 3], [1, -1]], float)
    rows = [{"label": "NO DAEDALUS small/large", "survivors_runs": base.tolist()},
            {"label": "DAEDALUS small/large 5%", "survivors_runs": curve.tolist()},
            {"label": "small/small", "survivors_runs": base.tolist()}]
    add_paired("7.2", rows)
    p = rows[1]["paired"]
    d = curve - base
    assert p["baseline"] == "NO DAEDALUS small/large" and p["runs"] == 4
    np.testing.assert_allclose(p["difference"], d.mean(axis=0))
    np.testing.assert_allclose(p["se"], d.std(axis=0, ddof=1) / 2.0)
    assert p["better_runs"] == [3, 3] and p["worse_runs"] == [0, 1]
    assert rows[1]["paired_difference"] == p["difference"][-1]
    assert rows[1]["paired_se"] == p["se"][-1]
    assert "paired" not in rows[0] and "paired" not in rows[2]


def test_json_prints_each_curve_and_the_paired_difference(tmp_path, capsys):
    assert main(["experiment", "online", "--figure", "7.2", "--quick", "--out",
                 str(tmp_path), "--json"]) == 0
    curves = json.loads(capsys.readouterr().out)["curves"]["7.2"]
    labels = [c["label"] for c in curves]
    assert labels == [c.label for c in FIGURES["7.2"]]
    for c in curves:
        assert len(c["survivors"]) == 5 and all(0 <= v <= 20 for v in c["survivors"])
    daedalus = curves[labels.index("DAEDALUS small/large 5%")]
    assert {"paired_difference", "paired_se", "paired"} <= set(daedalus)
    assert daedalus["paired"]["baseline"] == "NO DAEDALUS small/large"
    assert "Paired differences" in (tmp_path / "online.md").read_text()


def test_the_curves_start_from_the_rule_sets_their_captions_name():
    """Chapter 7: "All robots are trained with obstructed perception"; Fig 6.4's control:
    the offline EA "on this more difficult task" (large obstacles, no occlusion)."""
    from observer.experiments.online import FIGURES, rules_provenance

    for fig in ("7.2", "7.3", "7.4", "7.5", "table-7.1", "beyond"):
        for c in FIGURES[fig]:
            prov = rules_provenance("lj", c.rules)
            assert prov["occlusion"] is True, (fig, c.label, c.rules)
            for key in ("scenario", "population", "generations", "envs"):
                assert prov[key] is not None, (fig, c.label, key)
            radius = 30.0 if c.label == "large/large" else 10.0
            assert prov["obstacle_radius"] == radius, (fig, c.label)
    control = rules_provenance("lj", FIGURES["6.4"][0].rules)
    assert (control["occlusion"], control["obstacle_radius"], control["vmax"]) == (
        False, 30.0, 30.0)
    for c in FIGURES["6.4"][1:] + FIGURES["6.3"]:  # Ch. 6: no obstructed perception
        assert rules_provenance("lj", c.rules)["occlusion"] is False
    # the controls are evolved on the task they are tested on (1187, 1290), from a
    # clean tree: the five-stage corridor, without and with obstructed perception
    large = next(c for c in FIGURES["7.2"] if c.label == "large/large")
    for c, occlusion in ((FIGURES["6.4"][0], False), (large, True)):
        prov = rules_provenance("lj", c.rules)
        assert (prov["scenario"], prov["occlusion"], prov["dirty"]) == (
            "corridor", occlusion, False), (c.label, prov)


def test_no_shipped_rule_set_was_evolved_from_a_dirty_tree():
    import json
    from importlib import resources
    from pathlib import Path

    folder = Path(str(resources.files("agents") / "params"))
    for path in sorted(folder.glob("*.json")):
        prov = json.loads(path.read_text()).get("provenance") or {}
        if prov.get("kind") == "evolved" and "dirty" in prov:
            assert prov["dirty"] is False, path.name
