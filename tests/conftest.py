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


# What world.warm does not compile, compiled beside it: the fused and wide steps of
# examples/custom_law.py's spring (world.kernel.factory; the conformance and wide-step
# tests then load them from the user cache) on the other core while world.warm runs,
# and the built-in law's wide step (the engine bench's tiny run) once world.warm is done.
# On a cold cache each is tens of seconds a test would otherwise spend on one core.
_AHEAD = """
import sys
from dataclasses import replace
sys.path.insert(0, "examples")
from agents import params
from agents.law_registry import register_law
from world import scenario
from world.engine import BatchEngine
"""
AHEAD_SPRING = _AHEAD + """
from custom_law import SPRING, spring_kernel
law = register_law(replace(SPRING, kernel=spring_kernel))
sc = scenario.load("field", controller_law="spring", robots_count=6, obstacles_count=5,
                   world_steps=5)
BatchEngine(sc, [1], law.default_rules).step()
BatchEngine(sc, [1], law.default_rules, kernel_step="wide").step()
"""
AHEAD_WIDE = _AHEAD + """
sc = scenario.load("field", robots_count=6, obstacles_count=5, world_steps=5)
BatchEngine(sc, [1], params.load("lj"), kernel_step="wide").step()
"""


def pytest_sessionstart(session):
    """Compile the numba kernels once, before the first test (``world.warm``): on a cold
    cache (a fresh clone) compiling takes minutes on a loaded 2-core machine, and a test
    that happened to compile first would spend its timeout on it. AHEAD_SPRING's kernels
    compile at the same time on the other core, AHEAD_WIDE's after. Warm, this takes a
    second or two."""
    import subprocess
    import sys
    import time
    from pathlib import Path

    if hasattr(session.config, "workerinput"):
        return  # a pytest-xdist worker: the controller warmed the cache before it started
    t0 = time.monotonic()
    root = Path(__file__).resolve().parents[1]
    sys.stderr.write("warming the numba kernel cache (minutes on a cold cache, once)...\n")
    spring = subprocess.Popen([sys.executable, "-c", AHEAD_SPRING], cwd=root,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    out = subprocess.run([sys.executable, "-m", "world.warm", "--all"], capture_output=True,
                         text=True, timeout=3600)
    if out.returncode != 0:
        spring.kill()
        raise RuntimeError(f"python -m world.warm --all failed:\n{out.stderr[-3000:]}")
    wide = subprocess.run([sys.executable, "-c", AHEAD_WIDE], cwd=root, capture_output=True,
                          text=True, timeout=3600)
    try:
        _, err = spring.communicate(timeout=3600)
    except subprocess.TimeoutExpired:
        spring.kill()
        err = "timed out"
    # a kernel that did not compile here compiles in its test, which says what failed
    for name, code, why in (("the spring law's", spring.returncode, err),
                            ("the wide step's", wide.returncode, wide.stderr)):
        if code != 0:
            sys.stderr.write(f"{name} kernels did not compile ahead: {why[-500:]}\n")
    sys.stderr.write(f"{out.stdout.strip()}, and the spring law's and the wide steps "
                     f"({time.monotonic() - t0:.0f} s with start-up)\n")
