"""Bodies: what carries out the mind's velocity command.

The mind never knows which body it drives. A body can add what its own sensors see to
the perception the world sent, carry out the command, stop, and (on hardware) report
the measured pose.

- :class:`SimBody`: the world integrates the command; nothing to drive.
- ``firmware_bridge.maxelbot.MaxelbotBody``: motor and obstacle boards of a Maxelbot.
"""

from __future__ import annotations

import numpy as np

from agents.perception import Perception


class Body:
    """The body interface (see ``agents.conformance.body_api_test``)."""

    kind = "abstract"
    external_pose = False  # True: the world takes this body's pose from its reports

    def sense(self, perception: Perception) -> Perception:
        """Merge the body's own sensing into the world's perception (N = 1)."""
        return perception

    def act(self, command: np.ndarray) -> None:
        """Carry out a velocity command ``(D,)`` in units/tick."""

    def stop(self) -> None:
        """Motors off, now. Must be safe to call at any time, any number of times."""

    def pose(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(position, velocity)`` measured by the body, or None (the world knows)."""
        return None

    def close(self) -> None:
        self.stop()


class SimBody(Body):
    """A simulated robot: the world integrates, the body only remembers the command."""

    kind = "sim"

    def __init__(self) -> None:
        self.last_command: tuple[float, ...] | None = None
        self.stopped = True

    def act(self, command) -> None:
        self.last_command = tuple(float(c) for c in command)
        self.stopped = False

    def stop(self) -> None:
        self.last_command = None
        self.stopped = True
