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


# The kernel of examples/custom_law.py's spring (world.kernel.factory), compiled beside
# the built-in kernels: tests/test_law_conformance.py then loads it from the user cache.
SPRING_KERNEL = """
import sys
from dataclasses import replace
sys.path.insert(0, "examples")
from custom_law import SPRING, spring_kernel
from agents.law_registry import register_law
from world import scenario
from world.engine import BatchEngine
law = register_law(replace(SPRING, kernel=spring_kernel))
sc = scenario.load("field", controller_law="spring", robots_count=6, obstacles_count=5,
                   world_steps=5)
BatchEngine(sc, [1], law.default_rules).step()
"""


def pytest_sessionstart(session):
    """Compile the numba kernels once, before the first test (``world.warm``): on a cold
    cache (a fresh clone) compiling takes minutes on a loaded 2-core machine, and a test
    that happened to compile first would spend its timeout on it. The user law's kernel
    of the conformance test compiles at the same time on the other core. Warm, this
    takes a second or two."""
    import subprocess
    import sys
    import time
    from pathlib import Path

    t0 = time.monotonic()
    root = Path(__file__).resolve().parents[1]
    sys.stderr.write("warming the numba kernel cache (minutes on a cold cache, once)...\n")
    spring = subprocess.Popen([sys.executable, "-c", SPRING_KERNEL], cwd=root,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    out = subprocess.run([sys.executable, "-m", "world.warm", "--all"], capture_output=True,
                         text=True, timeout=3600)
    try:
        _, err = spring.communicate(timeout=3600)
    except subprocess.TimeoutExpired:
        spring.kill()
        err = "timed out"
    if out.returncode != 0:
        raise RuntimeError(f"python -m world.warm --all failed:\n{out.stderr[-3000:]}")
    if spring.returncode != 0:  # the conformance test compiles it and says what failed
        sys.stderr.write(f"the spring law's kernel did not compile ahead: {err[-500:]}\n")
    sys.stderr.write(f"{out.stdout.strip()}, and the spring law's "
                     f"({time.monotonic() - t0:.0f} s with start-up)\n")
