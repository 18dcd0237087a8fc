"""The measurement artifacts the docs cite are whole: each is an artifact with its
provenance, each was written by a command listed in docs/artifacts/regenerate.sh, and
the shipped evolved parameter sets are what the recorded evolutions produced."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from daedalus import artifacts

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted((ROOT / "docs" / "artifacts").glob("*.json"))
SCRIPT = (ROOT / "docs" / "artifacts" / "regenerate.sh").read_text(encoding="utf-8")


def test_there_are_artifacts():
    assert FILES, "docs/artifacts/ holds no artifact"


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_artifact_has_provenance_and_its_command_is_listed(path):
    doc = artifacts.read(path)
    prov = doc["provenance"]
    for key in ("command", "commit", "date", "nproc", "seconds"):
        assert prov.get(key) not in (None, ""), f"{path.name}: provenance lacks {key}"
    assert prov["command"].startswith("daedalus ")
    assert len(prov["commit"]) == 40, prov["commit"]
    listed = [ln.strip() for ln in SCRIPT.splitlines() if ln.startswith("daedalus ")]
    assert prov["command"] in listed, f"{path.name}: {prov['command']!r} not in regenerate.sh"
    sweep = doc["raw"].get("sweep") if isinstance(doc["raw"], dict) else None
    command = (prov["command"].replace("{value}", f"{sweep['value']:g}").replace("'", "")
               if sweep else prov["command"])  # a sweep's value: its template filled in
    assert "--artifact docs/artifacts/" + path.name in command


@pytest.mark.parametrize("artifact, shipped_name", [
    ("evolve-lj", "lj-evolved"), ("evolve-lj-occluded", "lj-occluded"),
    ("evolve-lj-large", "lj-large"), ("evolve-lj-large-clear", "lj-large-clear"),
    ("evolve-newtonian", "newtonian-evolved")])
def test_shipped_evolved_parameters_are_the_recorded_evolution(artifact, shipped_name):
    path = ROOT / "docs" / "artifacts" / f"{artifact}.json"
    if not path.exists():
        pytest.skip(f"{path.name} not measured")
    raw = artifacts.read(path)["raw"]
    shipped = json.loads((ROOT / "agents" / "params" / f"{shipped_name}.json").read_text())
    values = shipped["params"]
    values = list(values.values()) if isinstance(values, dict) else values
    np.testing.assert_array_equal(np.array(raw["best_params"], float), np.array(values, float))
    assert raw["generations"] == shipped["provenance"]["generations_done"]
    assert raw["best_penalty"] == pytest.approx(shipped["provenance"]["best_penalty"], abs=1e-9)


def test_reading_a_broken_artifact_names_the_file(tmp_path):
    bad = tmp_path / "x.json"
    bad.write_text("{not json")
    with pytest.raises(artifacts.ArtifactError, match="x.json"):
        artifacts.read(bad)
    bad.write_text('{"raw": 1}')
    with pytest.raises(artifacts.ArtifactError, match="not an artifact"):
        artifacts.read(bad)


def test_a_measuring_command_writes_its_artifact(tmp_path):
    """`--artifact` on an experiment: the raw result, the command as typed, the commit."""
    import subprocess
    import sys

    art = tmp_path / "mx.json"
    cmd = [sys.executable, "-m", "daedalus", "experiment", "maxelbot", "--quick", "--out",
           str(tmp_path / "out"), "--artifact", str(art), "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    doc = artifacts.read(art)
    assert doc["artifact"] == "experiment-maxelbot"
    assert doc["provenance"]["command"] == (
        f"daedalus experiment maxelbot --quick --out {tmp_path / 'out'} --artifact {art} --json")
    assert doc["provenance"]["nproc"] >= 1 and doc["provenance"]["seconds"] > 0
    printed = json.loads(proc.stdout)
    assert doc["raw"]["formations"] == printed["formations"]
    assert doc["raw"]["quick"] is True


def test_an_unwritable_artifact_path_fails_before_measuring(tmp_path):
    import subprocess
    import sys

    blocker = tmp_path / "file"
    blocker.write_text("")
    proc = subprocess.run([sys.executable, "-m", "daedalus", "experiment", "maxelbot", "--out",
                           str(tmp_path / "out"), "--artifact", str(blocker / "a.json")],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "--artifact" in proc.stderr
    assert not (tmp_path / "out").exists()  # nothing ran


def test_every_sweep_is_one_command_and_its_values_are_written_once():
    """The sweeps' values are written once (observer/experiments/sweeps.py): the script
    runs one ``--sweep NAME`` command per sweep, sets no swept field by hand, and every
    sweep artifact there is one value's of those commands."""
    from observer.experiments.sweeps import BY_NAME, artifact_name

    commands = [ln for ln in SCRIPT.splitlines() if ln.startswith("daedalus ")]
    swept = [ln for ln in commands if "--sweep " in ln]
    assert sorted(ln.split("--sweep ")[1].split()[0] for ln in swept) == sorted(BY_NAME)
    for name, (field, _values, _) in BY_NAME.items():
        assert not any(f"--learner-set {field}=" in ln for ln in commands), field
        line = next(ln for ln in swept if f"--sweep {name} " in ln)
        assert f"--artifact 'docs/artifacts/sweep-{name}-{{value}}.json'" in line, line
    want = {artifact_name(field, v) for field, values, _ in BY_NAME.values() for v in values}
    there = {p.name for p in (ROOT / "docs" / "artifacts").glob("sweep-*.json")}
    assert there == want
