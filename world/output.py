"""The world's outputs: the run record, the checkpoint and the observers' telemetry.

A mixin of ``world.process.World`` (it uses the world's engine, options and counters);
kept apart so the process module holds only the tick protocol.
"""

from __future__ import annotations

import logging
import os
import time
from pathlib import Path

import numpy as np

from agents import __version__
from agents.protocol.messages import encode_map, f8, i4
from world import checkpoint
from world.record import RecordWriter

log = logging.getLogger("daedalus.world")


class WorldOutput:
    def _open_record(self) -> None:
        if self.o.run_dir is None:
            return
        path = Path(self.o.run_dir) / "record.dmr"
        self._last_ckpt = time.monotonic()
        if self.o.resume:
            doc = checkpoint.load(self.o.run_dir)
            keep = checkpoint.restore(self, doc)
            with open(path, "r+b") as fh:  # drop ticks recorded after the checkpoint
                fh.truncate(keep)
            self.record = RecordWriter(path, append=True)
            self.checkpoint_tick = int(self.engine.tick)
            self._event("resume", -1, from_tick=int(self.engine.tick))
            log.warning("resumed run %s at tick %d", self.run, self.engine.tick)
            return
        self.record = RecordWriter(path)
        self.record.write(self.header())

    def _checkpoint(self) -> None:
        """Flush the record, then checkpoint the world with the record's size."""
        if self.record is None or not self.o.checkpoint_every:
            return
        now = time.monotonic()
        if now - self._last_ckpt < self.o.checkpoint_every:
            return
        self.record.flush()
        checkpoint.save(self, self.record.size())
        self._last_ckpt = now
        self.checkpoint_tick = int(self.engine.tick)

    def header(self) -> dict:
        eng, sc = self.engine, self.o.scenario
        lay = eng.layouts[0]
        return {
            "t": "header", "v": 1, "daedalus": __version__, "run": self.run,
            "scenario": sc.to_dict(), "seed": int(eng.seeds[0]), "n": self.N, "dim": self.D,
            "obstacles": f8(lay.obstacles), "radii": f8(lay.radii), "goals": f8(lay.goals),
            "walls": f8(lay.walls), "wall_radius": f8(lay.wall_radius),
            "start": f8(lay.start), "rules": f8(self.rules), "created": time.time(),
            "pid": os.getpid(), "mode": "bare" if self.o.bare else "lockstep" if not self.o.rate
            else f"realtime {self.o.rate:g} Hz", "security": self.o.security,
        }

    def _record_tick(self, res) -> None:
        if self.record is None:
            return
        eng = self.engine
        answered = self.table.got  # its action arrived in time (else it coasted)
        flags = (res.inside[0] * 1 | res.hit[0] * 2 | res.at_goal[0] * 4 | res.active[0] * 8
                 | eng.damaged[0] * 16 | self.joined * 32 | answered * 64).astype(np.uint8)
        self.record.write({
            "t": "tick", "tick": eng.tick, "pos": f8(eng.pos[0]), "vel": f8(eng.vel[0]),
            "flags": flags.tobytes(), "stage": i4(eng.stage[0]), "lcc": int(res.lcc[0]),
            "closed": [[int(s), int(v), int(d)] for _, s, v, d in res.closed],
            "commands": int(answered.sum()), "exchanges": self.exchanges,
            "w": f8(self.worthiness), "mu": f8(self.mutation_rates),
            "rv": i4(self.rules_version), "stuck": self.stuck.astype(np.uint8).tobytes(),
        })

    def _close_record(self) -> None:
        if self.record is None:
            return
        rec, self.record = self.record, None
        s = self.stats
        rec.write({
            "t": "end", "tick": self.engine.tick, "state": s.state, "reason": self.abort_reason,
            "joins": s.joins, "rejoins": s.rejoins, "deaths": s.deaths, "coasted": s.coasted,
            "late": s.late, "invalid": dict(s.invalid), "agents_alive": int(self.joined.sum()),
            "complete_ticks": s.complete, "overruns": s.overruns,
        })
        rec.close()

    def _telemetry(self, res) -> None:
        eng = self.engine
        self.telemetry_map = {
            "run": self.run, "tick": eng.tick, "state": self.stats.state,
            "rate": self.stats.tick_rate, "pos": f8(eng.pos[0]), "n": self.N, "dim": self.D,
            "joined": self.joined.astype(np.uint8).tobytes(),
            "ever": self.ever_joined.astype(np.uint8).tobytes(),
            "flags": ((res.inside[0] * 1 | res.at_goal[0] * 4 | res.active[0] * 8
                       | eng.damaged[0] * 16).astype(np.uint8)).tobytes(),
            "stage": i4(eng.stage[0]), "lcc": int(res.lcc[0]), "w": f8(self.worthiness),
            "mu": f8(self.mutation_rates), "rv": i4(self.rules_version),
            "stuck": self.stuck.astype(np.uint8).tobytes(), "invalid": dict(self.stats.invalid),
            "deaths": self.stats.deaths, "rejoins": self.stats.rejoins,
            "survivors": self.survivors, "exchanges_total": self.exchanges_total,
        }
        self.tele_pub.put(encode_map("telemetry", self.telemetry_map))


