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
