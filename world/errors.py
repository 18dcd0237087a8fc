"""The world's user-facing errors, below every module that raises them (the scenario
loader and the floor-plan reader both do, and neither imports the other's caller)."""

from __future__ import annotations


class ScenarioError(ValueError):
    """A user mistake in a scenario file or override; the message is one line."""
