"""The code stays lint-clean (ruff, the rules in pyproject.toml) and its packages keep
their dependency order (import-linter, the contract in pyproject.toml)."""

from __future__ import annotations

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
