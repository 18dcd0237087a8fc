"""The full experiments (``pytest -m slow``; tens of minutes on two cores, never in CI).

They check that every output of the thesis-scale runs is produced and well-formed;
the numbers themselves are reported in docs/results.md, never asserted against the
thesis (a result is measured, not tuned).
"""

from __future__ import annotations

import csv
import json

import pytest

from daedalus.cli.main import main

pytestmark = pytest.mark.slow


def test_full_chapter_5_grid(tmp_path, capsys):
    assert main(["experiment", "offline", "--out", str(tmp_path), "--json"]) == 0
    rows = list(csv.DictReader(open(tmp_path / "offline.csv")))
    assert len(rows) == 2 * 2 * 5 * 5 and all(r["runs"] == "50" for r in rows)
    for name in ("fig-5.4.png", "fig-5.5.png", "fig-5.7.png", "fig-5.8.png", "tables.md"):
        assert (tmp_path / name).stat().st_size > 1000


def test_full_chapters_6_7_set(tmp_path, capsys):
    assert main(["experiment", "online", "--figure", "all", "--runs", "100",
                 "--out", str(tmp_path), "--json"]) == 0
    data = json.loads((tmp_path / "online.json").read_text())
    assert set(data) >= {"6.3", "6.4", "7.2", "7.3", "7.4", "7.5", "table-7.1", "beyond"}
    assert all(r["runs"] == 100 for rows in data.values() for r in rows)


def test_thesis_scale_evolution(tmp_path):
    assert main(["evolve", "--law", "lj", "--out", str(tmp_path / "lj"), "--no-plots"]) == 0
    assert (tmp_path / "lj" / "best.json").exists()


def test_daedalus_learns_in_fig_7_2_at_30_runs(tmp_path, capsys):
    """The defaults' paired gain at goal 5 (DAEDALUS small/large 5% minus NO DAEDALUS
    small/large, 30 paired runs) is more than three standard errors; every curve that
    starts from the small-obstacle rules names rules evolved with obstructed perception."""
    assert main(["experiment", "online", "--figure", "7.2", "--runs", "30",
                 "--out", str(tmp_path), "--json"]) == 0
    curves = json.loads(capsys.readouterr().out)["curves"]["7.2"]
    daedalus = next(c for c in curves if c["label"] == "DAEDALUS small/large 5%")
    assert daedalus["paired_difference"] > 3 * daedalus["paired_se"], daedalus
    for c in curves:
        if c["label"] != "large/large":
            assert c["rules_provenance"]["occlusion"] is True, c["label"]
