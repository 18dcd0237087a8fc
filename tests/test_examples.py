"""Every script of examples/ runs at a tiny size, and a user's fitness reaches the
evolution workers by its import path."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 3


def _printed_command(script: Path) -> list[str]:
    """The ``--tiny`` command the script's docstring prints, as an argv: the project's
    venv Python as printed when there is one (a fresh clone after the README's install),
    else this Python."""
    import ast
    import shlex

    doc = ast.get_docstring(ast.parse(script.read_text())) or ""
    lines = [x.strip() for x in doc.splitlines()
             if x.strip().startswith(".venv/bin/python examples/") and "--tiny" in x]
    assert lines, f"{script.name}'s docstring gives no '.venv/bin/python examples/... --tiny'"
    argv = shlex.split(lines[0].split("#")[0])
    if not (ROOT / argv[0]).exists():
        argv[0] = sys.executable
    return argv


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs_as_its_docstring_prints(script):
    out = subprocess.run(_printed_command(script), capture_output=True, text=True,
                         timeout=300, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip()


def _evolve(tmp_path, fitness: str, workers: int):
    env = {**os.environ, "PYTHONPATH": str(ROOT / "examples")}
    return subprocess.run(
        [sys.executable, "-m", "daedalus", "evolve", "--fitness", fitness, "--population", "4",
         "--generations", "2", "--envs", "1", "--robots", "6", "--steps", "100",
         "--workers", str(workers), "--out", str(tmp_path / "ev"), "--no-plots", "--json"],
        capture_output=True, text=True, timeout=300, cwd=ROOT, env=env)


def test_a_users_fitness_by_import_path_runs_in_worker_processes(tmp_path):
    out = _evolve(tmp_path, "custom_fitness:no_lattice", workers=2)
    assert out.returncode == 0, out.stderr[-3000:]
    doc = json.loads((tmp_path / "ev" / "checkpoint.json").read_text())
    assert doc["fitness"] == "custom_fitness:no_lattice"
    # the penalty is the example's (integers: collisions + 10 per missing robot)
    assert float(doc["best_penalty"]).is_integer()


def test_an_unknown_fitness_is_one_line(tmp_path):
    out = _evolve(tmp_path, "nope", workers=1)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "unknown fitness 'nope'" in out.stderr


def test_a_users_study_takes_at_most_60_lines_of_code():
    """examples/custom_experiment.py is a whole study on the experiment layer (cells,
    a reporter on the shared step loop, paired statistics, files): its code, without
    docstrings, comments and blank lines, fits in 60 lines."""
    import ast

    path = ROOT / "examples" / "custom_experiment.py"
    tree = ast.parse(path.read_text())
    docs = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        first = body[0] if isinstance(body, list) and body else None
        if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
                and isinstance(first.value.value, str):
            docs.update(range(first.lineno, first.end_lineno + 1))
    code = [n for n, line in enumerate(path.read_text().splitlines(), 1)
            if line.strip() and not line.strip().startswith("#") and n not in docs]
    assert len(code) <= 60, len(code)
