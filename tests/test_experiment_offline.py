"""The Chapter 5 study: the quick grid writes every table and figure; thesis data sane."""

from __future__ import annotations

import csv
import json

from daedalus.cli.main import main
from observer.thesis_offline import TABLES, THESIS, thesis_value

TABLE_5_13 = {  # (law, robots) -> (collisions, connectivity, reachability, time to goal)
    ("newtonian", 40): (0, 23, 52, None), ("newtonian", 60): (3, 60, 0, None),
    ("newtonian", 80): (3, 80, 0, None), ("newtonian", 100): (4, 100, 0, None),
    ("lj", 40): (0, 23, 98, 580), ("lj", 60): (0, 37, 98, 620),
    ("lj", 80): (2, 53, 98, 660), ("lj", 100): (4, 68, 98, 690),
}


def test_transcribed_tables_agree_with_the_summary_table():
    """Table 5.13 repeats the 100-obstacle column of Tables 5.1-5.8: a transcription check."""
    for (law, robots), values in TABLE_5_13.items():
        for metric, v in zip(("collisions", "connectivity", "reachability", "time_to_goal"),
                             values):
            assert thesis_value(law, False, metric, robots, 100) == v, (law, robots, metric)


def test_every_table_has_25_cells():
    for key, grid in THESIS.items():
        assert len(grid) == 25, key


def test_quick_experiment_writes_every_table_and_figure(tmp_path, capsys):
    out = tmp_path / "exp"
    rc = main(["experiment", "offline", "--quick", "--runs", "1", "--steps", "120",
               "--workers", "1", "--out", str(out), "--json"])
    assert rc == 0
    result = json.loads(capsys.readouterr().out)
    md = (out / "tables.md").read_text()
    for number, *_ in TABLES:
        assert f"Table {number}:" in md
    assert "Table 5.13" in md
    rows = list(csv.DictReader(open(out / "offline.csv")))
    assert len(rows) == result["cells"] == 16  # 2 laws x 2 safety x 2 robots x 2 obstacles
    assert {r["law"] for r in rows} == {"lj", "newtonian"}
    for name in ("fig-5.4.png", "fig-5.5.png", "fig-5.7.png", "fig-5.8.png"):
        assert (out / name).stat().st_size > 10_000
    # Every reachability we report is a percentage of what the engine measured.
    assert all(0.0 <= float(r["reachability"]) <= 100.0 for r in rows)


def test_bad_options_are_user_errors(tmp_path, capsys):
    assert main(["experiment", "offline", "--quick", "--laws", "gas",
                 "--out", str(tmp_path / "x")]) == 2
    assert main(["experiment", "offline", "--quick", "--rules-lj", str(tmp_path / "none.json"),
                 "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "none.json" in err
