"""``daedalus readings``: headlines computed from artifacts, paired where the runs allow."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from daedalus import artifacts
from observer.experiments import readings as rd

ROOT = Path(__file__).resolve().parents[1]
FIRST = ROOT / "docs" / "artifacts" / "first-build"


def _row(label, runs):
    runs = np.asarray(runs, float)
    surv = np.repeat(runs[:, None], 5, axis=1)
    return {"label": label, "runs": len(runs), "robots": 60, "survivors": surv.mean(0).tolist(),
            "survivors_std": surv.std(0).tolist(), "survivors_runs": surv.tolist()}


def test_paired_difference_when_both_curves_kept_their_runs():
    a, b = [30, 32, 29, 35], [28, 28, 30, 30]
    online = {"results": {"7.2": [_row("A", a), _row("B", b)]}}
    g = rd.difference(online, "7.2", "A", "7.2", "B")
    d = np.subtract(a, b)
    assert g["paired"] and g["difference"] == pytest.approx(d.mean())
    assert g["se"] == pytest.approx(d.std(ddof=1) / 2) and g["better_runs"] == 3
    del online["results"]["7.2"][0]["survivors_runs"]
    u = rd.difference(online, "7.2", "A", "7.2", "B")
    assert not u["paired"]
    assert u["se"] == pytest.approx(math.hypot(np.std(a) / 2, np.std(b) / 2))


@pytest.mark.skipif(not (FIRST / "experiment-online.json").exists(), reason="not measured")
def test_headlines_of_the_first_build_artifacts():
    off = artifacts.read(FIRST / "experiment-offline.json")["raw"]
    on = artifacts.read(FIRST / "experiment-online.json")["raw"]
    doc = rd.readings({"first": (off, on)}, {})
    o = doc["columns"]["first"]["offline"]
    lj = [r for r in off["rows"] if r["law"] == "lj" and not r["safety_zone"]]
    assert o["lj_cells"] == len(lj)
    assert o["lj_worst"]["reachability"] == min(r["reachability"] for r in lj)
    gain = doc["columns"]["first"]["online"]["fig_7_2_gain"]
    by = {r["label"]: r for r in on["results"]["7.2"]}
    expect = (by["DAEDALUS small/large 5%"]["survivors"][4]
              - by["NO DAEDALUS small/large"]["survivors"][4])
    assert gain["difference"] == pytest.approx(expect)
    text = rd.markdown(doc)
    assert "| thesis headline | first |" in text and "not measured" not in text


def test_cli_refuses_a_docs_file_without_the_block(tmp_path):
    doc = tmp_path / "x.md"
    doc.write_text("# nothing here\n")
    out = subprocess.run([sys.executable, "-m", "daedalus", "readings", "--docs", str(doc)],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 2 and "readings:begin" in out.stderr
    assert doc.read_text() == "# nothing here\n"


def test_sweep_rule_takes_the_middle_of_the_longest_agreeing_stretch():
    from observer.experiments.readings import sweep_choice

    def g(d, se):
        return {"difference": d, "se": se}

    # the patience sweep as first measured: only 20 and 40 agree -> 30
    first = [(5, g(4.0, .44)), (10, g(2.31, .33)), (20, g(1.38, .33)), (40, g(1.10, .32)),
             (80, g(0.66, .30))]
    assert sweep_choice(first, 30, integer=True)["range"] == [20, 40]
    assert sweep_choice(first, 30, integer=True)["default"] == 30
    # a longer stretch wins; its middle is the default
    flat = [(1, g(1.0, .5)), (2, g(1.1, .5)), (4, g(1.2, .5)), (8, g(3.0, .5))]
    assert sweep_choice(flat, 8) == {"range": [1, 4], "default": 2.5,
                                     "agree": [True, True, False], "values": [1, 2, 4, 8]}
    # no agreeing neighbours: the default stays; an unmeasured value is skipped
    steep = [(1, g(5.0, .1)), (2, None), (3, g(1.0, .1))]
    assert sweep_choice(steep, 2)["range"] is None and sweep_choice(steep, 2)["default"] == 2
    # a tie between equally long stretches: the one holding the current default
    tie = [(1, g(1.0, .5)), (2, g(1.1, .5)), (3, g(5.0, .5)), (4, g(5.1, .5))]
    assert sweep_choice(tie, 4)["range"] == [3, 4]
    assert sweep_choice(tie, 9)["range"] == [1, 2]
