"""``daedalus experiment online --sweep NAME``: every value of the sweep (written once, in
observer/experiments/sweeps.py), each in its own folder and artifact, equal row for
row to the single command of that value; bad command lines fail in one line, before
anything runs."""

from __future__ import annotations

import json
import subprocess
import sys

from daedalus import artifacts
from observer.experiments.sweeps import BY_NAME

QUICK = ["experiment", "online", "--figure", "7.2", "--quick", "--runs", "1", "--steps",
         "150", "--only-paired", "--workers", "1"]


def daedalus(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "daedalus", *args], capture_output=True,
                          text=True, timeout=timeout)


def _timeless(x):
    """``x`` without its wall times (the only values two equal runs may differ in)."""
    if isinstance(x, dict):
        return {k: _timeless(v) for k, v in x.items() if k != "seconds"}
    if isinstance(x, list):
        return [_timeless(v) for v in x]
    return x


def _rows(path):
    raw = artifacts.read(path)["raw"]
    return _timeless(raw["results"]), raw["learner_set"]


def test_a_sweep_runs_every_value_as_its_single_command_does(tmp_path):
    field, values, _ = BY_NAME["patience"]
    proc = daedalus(*QUICK, "--sweep", "patience", "--out", str(tmp_path / "s-{value}"),
                    "--artifact", str(tmp_path / "s-{value}.json"), "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["field"] == field and doc["values"] == list(values)
    assert len(doc["results"]) == len(values)
    for v in values:
        assert (tmp_path / f"s-{v:g}" / "online.md").exists()
        raw = artifacts.read(tmp_path / f"s-{v:g}.json")["raw"]
        assert raw["sweep"] == {"name": "patience", "field": field, "value": v}
        assert raw["learner_set"] == {field: v}
        assert str(tmp_path / "s-{value}.json") in artifacts.read(
            tmp_path / f"s-{v:g}.json")["provenance"]["command"]
    # the sweep's value equals that value's own command, row for row
    v = values[1]
    one = daedalus(*QUICK, "--learner-set", f"{field}={v:g}", "--out", str(tmp_path / "one"),
                   "--artifact", str(tmp_path / "one.json"))
    assert one.returncode == 0, one.stderr
    assert _rows(tmp_path / "one.json") == _rows(tmp_path / f"s-{v:g}.json")


def test_a_sweep_refuses_what_it_cannot_do_in_one_line(tmp_path, capsys):
    from daedalus.cli.main import main

    cases = [
        ["--out", str(tmp_path / "flat")],  # one folder for every value
        ["--out", str(tmp_path / "o-{value}"), "--artifact", str(tmp_path / "a.json")],
        ["--out", str(tmp_path / "o-{value}"), "--learner-set", "patience=3"],
        ["--out", str(tmp_path / "o-{value}"), "--distributed"],
    ]
    for extra in cases:
        assert main([*QUICK, "--sweep", "patience", *extra]) == 2, extra
        err = capsys.readouterr().err
        assert err.strip().count("\n") == 0 and "--sweep" in err, err
    assert not list(tmp_path.iterdir())  # refused before any folder is made
