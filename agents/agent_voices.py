"""What an agent hears from its run beside its perceptions: the world's status and the
operator's commands (a mixin of ``agents.process.Agent``).

Both are validated (an invalid one is counted by reason, never raised) and only the
agent's own run is heard. A status can end the run (``ended``/``aborted``: the agent
exits 0), pause it (the body stops), or tell that another world process now runs it (a
resumed world: the agent stops its body and rejoins); a command ``abort``, ``stop`` or
``pause`` stops the body, ``abort`` ends the agent too.
"""

from __future__ import annotations

import logging
import time

from agents.protocol.messages import CommandMsg, ProtocolError, StatusMsg

log = logging.getLogger("daedalus.agent")


class RunVoices:
    """Needs the agent's ``run``, ``id``, ``world``, ``state``, ``body``, ``history``,
    ``_lock``, ``_world_gone``, ``_restarted_by``, ``_last_seen``, ``_finish`` and
    ``_count``."""

    def _on_status(self, data: bytes) -> None:
        try:
            s = StatusMsg.decode(data)
        except ProtocolError as exc:
            self._count(f"status: {exc}")
            return
        if s.run != self.run:
            return
        if s.world and self.world and s.world != self.world:
            # Another world process runs this run now (resumed after its predecessor
            # died): its "waiting" status must not pass for the joined world's voice.
            if self.state is not None and not self._world_gone:
                self.body.stop()
                self._world_gone, self._restarted_by = "restarted", s.world
            return
        if s.checkpoint > 0:
            with self._lock:
                self.history.checkpointed(s.checkpoint)
        if s.state != "running":
            # A running world proves itself by this agent's perceptions alone: one that
            # declared the agent dead (a cut shorter than the agent's own lease) still
            # sends status to everyone, and must not keep the agent from rejoining.
            self._last_seen = time.monotonic()
        if s.state in ("ended", "aborted") and self.state is not None:
            log.info("agent %d: run %s at tick %d", self.id, s.state, s.tick)
            self._finish(0, s.state)
        elif s.state == "paused":
            self.body.stop()

    def _on_command(self, data: bytes) -> None:
        try:
            c = CommandMsg.decode(data)
        except ProtocolError as exc:
            self._count(f"command: {exc}")
            return
        if c.run != self.run:
            return
        if c.verb in ("abort", "stop", "pause"):
            self.body.stop()
            log.warning("agent %d: operator %s: %s (body stopped)", self.id, c.operator, c.verb)
        if c.verb == "abort":
            self._finish(0, "aborted")
