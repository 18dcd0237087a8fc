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
