"""An agent's recent minds, so it can go back with a world resumed from its checkpoint.

A world killed with ``kill -9`` and resumed (``daedalus world --resume``) continues
from its newest checkpoint at tick T: it has forgotten every tick after T. An agent
whose mind learned on those ticks must forget them too, or the resumed run would not
be the run that was interrupted: the world's checkpoint at T and every agent's mind
before perception T together make one consistent cut of the distributed state.

The world announces its newest durable checkpoint tick in its status
(``StatusMsg.checkpoint``); the agent keeps the mind it had before each perception
from that tick on (older ones can never be asked for again) and, on a join reply from
a new incarnation of its world at tick T, takes back the mind it had before T.
"""

from __future__ import annotations

from collections import OrderedDict

from agents.mind import MindState

MAX_KEPT = 5000  # a world that never announces a checkpoint: bound the memory anyway


class MindHistory:
    """The minds of one robot before each perception tick from ``keep_from`` on."""

    def __init__(self, max_kept: int = MAX_KEPT):
        self.max_kept = max_kept
        self.keep_from = -1
        self._minds: OrderedDict[int, MindState] = OrderedDict()

    def __len__(self) -> int:
        return len(self._minds)

    def keep(self, tick: int, state: MindState) -> None:
        """Remember a copy of ``state``, the mind before perception ``tick``."""
        if tick < self.keep_from:
            return
        self._minds[tick] = state.select(slice(None))
        self._minds.move_to_end(tick)
        while len(self._minds) > self.max_kept:
            self._minds.popitem(last=False)

    def checkpointed(self, tick: int) -> None:
        """The world's newest durable checkpoint is at ``tick``: forget older minds."""
        if tick <= self.keep_from:
            return
        self.keep_from = tick
        for t in [t for t in self._minds if t < tick]:
            del self._minds[t]

    def before(self, tick: int) -> MindState | None:
        """A copy of the mind before perception ``tick``, or None if it is not kept."""
        state = self._minds.get(tick)
        return None if state is None else state.select(slice(None))

    def newest(self) -> int | None:
        """The newest tick kept (None: none)."""
        return next(reversed(self._minds), None)

    def clear(self) -> None:
        self._minds.clear()
        self.keep_from = -1
