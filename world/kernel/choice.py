"""Which step to take, measured on the engine's own steps: one thread, or every thread.

A step on more than one numba thread is only faster while its threads have cores to
run on. Beside another busy process on a 2-core machine, one of them shares a core, a
parallel region waits for it at its barrier, and bench engine measured two threads at
0.02x-0.5x one thread (docs/physics.md, "Threads that never make it slower"). No rule
fixed in advance can know the machine's load, so ``kernel_step="auto"`` measures it:

- **trial**: the two candidates, one thread (the fused step) and every thread (the wide
  step for one large environment, else the fused step over the environments), take
  turns in ``ROUNDS`` rounds; in a round each runs a block of steps lasting at least
  ``BLOCK_S`` (a few of the scheduler's time slices: a stall at a barrier is a rare,
  long step, so the blocks' mean time per step counts it and a median would not). Each
  candidate's first step is untimed (a compile, a cache load, the buffers). The threads
  are kept only if their mean step time is below ``MARGIN`` x one thread's: a second
  core must earn its place, it is taken from whatever else runs. A round that leaves the
  threads beyond ``CLEAR_LOSS`` x one thread's mean ends the trial there (beside a busy
  process the first round decides, and the later ones would only cost).
- **hold**: the kept candidate runs; a new trial comes after ``RECHECK_S`` seconds of
  wall time, twice as long each time the choice holds (up to ``RECHECK_MAX_S``), and at
  once when the kept candidate's mean step time over the last ``WINDOW_S`` has grown
  past ``DRIFT`` x its trial's (load came, or the swarm changed).

Every candidate gives the same results bit for bit (tests/test_kernel_wide.py), so a
switch changes only the speed; a trial costs at most ``ROUNDS`` blocks of the slower
candidate per recheck.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

ROUNDS = 3  # blocks per candidate in a trial
BLOCK_S = 0.01  # s: the least a block of steps lasts
MARGIN = 0.95  # threads are kept when their mean step time is below this x one thread's
RECHECK_S = 2.0  # s of wall time to the first recheck
RECHECK_MAX_S = 64.0  # s: the longest a choice goes unchecked
CLEAR_LOSS = 1.5  # x one thread's mean after a round: the threads lose, the trial ends
DRIFT = 1.3  # x the trial's mean step time: a window beyond this starts a trial at once
WINDOW_S = 0.25  # s: the window of the kept candidate's mean step time


@dataclass
class StepChooser:
    """Alternates two candidates (``0``: one thread, ``1``: every thread) and keeps the
    faster. ``pick()`` names the candidate for the next step; ``record(seconds)`` gives
    that step's wall time. ``clock``: seconds (monotonic), for the recheck schedule."""

    clock: object = time.perf_counter
    kept: int = 0
    trials: int = 0
    switches: int = 0
    _warm: set = field(default_factory=set)
    _picked: int = 0
    _in_trial: bool = True
    _turn: int = 0  # the candidate whose block runs in the trial
    _blocks: int = 0  # blocks finished in the trial
    _block: list = field(default_factory=lambda: [0.0, 0])  # (seconds, steps) so far
    _sums: dict = field(default_factory=dict)  # candidate -> [seconds, steps] in the trial
    _mean: float = 0.0  # the kept candidate's mean step time in its trial
    _window: list = field(default_factory=lambda: [0.0, 0])
    _interval: float = RECHECK_S
    _next_check: float = 0.0

    def __post_init__(self):
        self._interval = RECHECK_S  # read here, not at import (tests shorten it)
        self._start_trial()

    def _start_trial(self) -> None:
        self._in_trial, self._turn, self._blocks = True, 0, 0
        self._block, self._sums = [0.0, 0], {0: [0.0, 0], 1: [0.0, 0]}
        self.trials += 1

    def pick(self) -> int:
        """The candidate for the next step."""
        self._picked = self._turn if self._in_trial else self.kept
        return self._picked

    def record(self, seconds: float) -> None:
        """The wall time of the step just taken with the last :meth:`pick`."""
        c = self._picked
        if c not in self._warm:  # its first step: a compile or a cache load, not its speed
            self._warm.add(c)
        elif self._in_trial:
            self._block[0] += seconds
            self._block[1] += 1
            if self._block[0] >= BLOCK_S:
                self._sums[c][0] += self._block[0]
                self._sums[c][1] += self._block[1]
                self._block, self._blocks, self._turn = [0.0, 0], self._blocks + 1, 1 - c
                if self._blocks == 2 * ROUNDS or (c == 1 and self._clear_loss()):
                    self._decide()
        else:
            self._window[0] += seconds
            self._window[1] += 1
            if self._window[0] >= WINDOW_S:
                drifted = self._window[0] / self._window[1] > DRIFT * self._mean
                self._window = [0.0, 0]
                if drifted or self.clock() >= self._next_check:
                    self._start_trial()

    def _clear_loss(self) -> bool:
        """After a round: are the threads so far behind that more rounds would only cost?"""
        (s0, n0), (s1, n1) = self._sums[0], self._sums[1]
        return s1 / n1 > CLEAR_LOSS * (s0 / n0)

    def _decide(self) -> None:
        one, many = (s / n for s, n in (self._sums[0], self._sums[1]))
        kept = 1 if many < MARGIN * one else 0
        if kept != self.kept:
            self.switches += 1
            self._interval = RECHECK_S
        elif self.trials > 1:
            self._interval = min(2.0 * self._interval, RECHECK_MAX_S)
        self.kept, self._mean, self._in_trial = kept, (many if kept else one), False
        self._window = [0.0, 0]
        self._next_check = self.clock() + self._interval

    def state(self) -> dict:
        """What it chose and how often it measured: ``{"kept": "one thread" | "every
        thread", "trials", "switches", "measuring"}`` (measuring: a trial is under way)."""
        return {"kept": ("every thread" if self.kept else "one thread"),
                "trials": self.trials, "switches": self.switches,
                "measuring": self._in_trial}
