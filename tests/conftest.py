"""Shared fixtures: small scenarios and the shipped rules."""

from __future__ import annotations

import numpy as np
import pytest

from agents import params
from world import scenario


@pytest.fixture(scope="session")
def lj_rules() -> np.ndarray:
    return params.load("lj")


@pytest.fixture(scope="session")
def newtonian_rules() -> np.ndarray:
    return params.load("newtonian")


@pytest.fixture
def field():
    return scenario.load("field")


def small_field(**over):
    """A field scenario with overrides (helper for parametrized tests)."""
    return scenario.load("field", **over)


def pytest_sessionstart(session):
    """Compile the numba kernels once, before the first test (``world.warm``): on a cold
    cache (a fresh clone) compiling takes minutes on a loaded 2-core machine, and a test
    that happened to compile first would spend its timeout on it. Warm, this takes a
    second or two."""
    import subprocess
    import sys
    import time

    t0 = time.monotonic()
    sys.stderr.write("warming the numba kernel cache (minutes on a cold cache, once)...\n")
    out = subprocess.run([sys.executable, "-m", "world.warm", "--all"], capture_output=True,
                         text=True, timeout=3600)
    if out.returncode != 0:
        raise RuntimeError(f"python -m world.warm --all failed:\n{out.stderr[-3000:]}")
    sys.stderr.write(f"{out.stdout.strip()} ({time.monotonic() - t0:.0f} s with start-up)\n")
