"""The code stays lint-clean (ruff, the rules in pyproject.toml) and its packages keep
their dependency order (import-linter, the contract in pyproject.toml); an import inside
a function says why it is not at the top."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool(name: str) -> str:
    path = shutil.which(name) or str(Path(sys.executable).parent / name)
    if not Path(path).exists():
        pytest.fail(f"{name} is not installed (it is in the dev extra of pyproject.toml)")
    return path


def test_ruff_reports_nothing():
    out = subprocess.run([_tool("ruff"), "check", str(ROOT)], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stdout[-3000:]


def test_package_layers_hold():
    """agents < world, firmware_bridge < observer < daedalus: no import points upward."""
    out = subprocess.run([_tool("lint-imports"), "--no-cache"], capture_output=True, text=True,
                         timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stdout[-3000:]
    assert "0 broken" in out.stdout


# Packages a function may import without a word of its own: the reason is given here
# once (an optional extra, a platform module, or a binding only a live session needs).
OPTIONAL_IMPORTS = {
    "matplotlib": "pictures only (about 1 s to import with pyplot)",
    "PIL": "movie frames only (world.maps has its own # lazy: reason)",
    "imageio_ffmpeg": "the movie extra (MP4), else an animated GIF",
    "serial": "the hw extra (pyserial), for a serial Maxelbot board",
    "smbus2": "the hw extra, for an I2C Maxelbot board",
    "distributed": "the cluster extra (Dask)",
    "cryptography": "only when a run makes its TLS certificates (about 0.15 s)",
    "termios": "POSIX terminals only",
    "tty": "POSIX terminals only",
    "zenoh": "only code that opens a session needs the binding; the rest of these modules "
             "(argument checks, codecs, offline runs, tests) works without one",
    "pytest": "the test tool, not a dependency of the package",
}
LAZY_DIRS = ("agents", "world", "observer", "firmware_bridge", "daedalus")
CLI_DIRS = ("daedalus/cli/", "daedalus/bench/")  # imports there buy start-up time


def _function_imports(tree):
    """The Import/ImportFrom nodes nested in a (async) function, at any depth."""
    found = []

    def visit(node, inside: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                visit(child, True)
                continue
            if inside and isinstance(child, (ast.Import, ast.ImportFrom)):
                found.append(child)
            visit(child, inside)

    visit(tree, False)
    return found


def test_imports_inside_functions_say_why():
    """An import inside a function (outside the CLI) is an optional package of
    OPTIONAL_IMPORTS or says why it is not at the top: ``# lazy: <reason>`` on its line
    or the line above."""
    bad = []
    for pkg in LAZY_DIRS:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if rel.startswith(CLI_DIRS):
                continue
            src = path.read_text(encoding="utf-8")
            lines = src.splitlines()
            for node in _function_imports(ast.parse(src)):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                else:
                    names = ["." * node.level + (node.module or "")]
                if all(n.split(".")[0] in OPTIONAL_IMPORTS for n in names):
                    continue  # (a relative name's first part is "": never optional)
                said = lines[max(0, node.lineno - 2):node.lineno]  # the line above, its own
                if not any("# lazy:" in line for line in said):
                    bad.append(f"{rel}:{node.lineno} {', '.join(names)}")
    assert not bad, ("imports inside functions with no reason: move them to the top, or "
                     "add '# lazy: <reason>' (see OPTIONAL_IMPORTS):\n" + "\n".join(bad))


MAX_FUNCTION_LINES = 80  # signature, docstring and body: a screen and a bit


def test_no_function_is_longer_than_a_screen():
    """Every function of the packages (the CLI's parsers included) is at most
    MAX_FUNCTION_LINES long: a longer one is split into named pieces."""
    long = []
    for pkg in LAZY_DIRS:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    size = node.end_lineno - node.lineno + 1
                    if size > MAX_FUNCTION_LINES:
                        long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} "
                                    f"({size} lines)")
    assert not long, "functions over a screen long:\n" + "\n".join(long)
