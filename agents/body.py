"""Bodies: what carries out the mind's velocity command.

The mind never knows which body it drives. A body can add what its own sensors see to
the perception the world sent, carry out the command, stop, and (on hardware) report
the measured pose.

- :class:`SimBody`: the world integrates the command; nothing to drive.
- ``firmware_bridge.maxelbot.MaxelbotBody``: motor and obstacle boards of a Maxelbot.
"""

from __future__ import annotations

import math

import numpy as np

from agents.perception import Perception


class Body:
    """The body interface (see ``agents.conformance.body_api_test``)."""

    kind = "abstract"
    external_pose = False  # True: the world takes this body's pose from its reports
    # True before the first command, after stop() and after a refused command; False while
    # carrying out a valid non-zero command (a zero command may count either way).
    stopped = True
    # True: sense/act/pose may run on a Zenoh callback thread while stop() runs on the
    # asyncio loop (the agent's callback tick path); a body driving hardware says False
    # and its agent ticks on the loop instead.
    thread_safe = False

    def sense(self, perception: Perception) -> Perception:
        """Merge the body's own sensing into the world's perception (N = 1)."""
        return perception

    def act(self, command: np.ndarray) -> None:
        """Carry out a velocity command ``(D,)`` in units/tick. A non-finite command
        (NaN or +-inf in any component) is refused: the body does what ``stop()`` does."""

    def stop(self) -> None:
        """Motors off, now. Must be safe to call at any time, any number of times."""

    def pose(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(position, velocity)`` measured by the body, or None (the world knows)."""
        return None

    def close(self) -> None:
        self.stop()


class SimBody(Body):
    """A simulated robot: the world integrates, the body only remembers the (last valid)
    command; a non-finite one is refused like ``stop()`` (``last_command`` None)."""

    kind = "sim"
    thread_safe = True  # act() only records the command

    def __init__(self) -> None:
        self.last_command: tuple[float, ...] | None = None
        self.stopped = True

    def act(self, command) -> None:
        c = tuple(map(float, command))
        if not all(map(math.isfinite, c)):
            self.stop()  # refused: a malformed command is never carried out
            return
        self.last_command = c
        self.stopped = False

    def stop(self) -> None:
        self.last_command = None
        self.stopped = True
