"""The DAEDALUS learner's per-robot state: one typed structure of arrays.

``MindState.learner`` holds it for a DAEDALUS mind (a user learner keeps a dict of its
own arrays, ``agents.learner_registry``). Every array has leading axis N, one row per
robot; ``items()`` and ``type(x)(**arrays)`` work the same for this and for a dict, so
``MindState.select``, the snapshots and the conformance checks treat both alike.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

# the learner's counts of rules events, per robot (read by the experiments, never by the
# learner): mutations drawn per block (``drawn_rr`` ...) and replies adopted, and, each
# ``*_changed``, those that changed the acted-by rules
COUNTS = ("drawn_rr", "drawn_or", "drawn_gr", "replies")


@dataclass
class LearnerArrays:
    """Per robot (all ``(N,)`` unless noted; ticks are world ticks)."""

    ema: np.ndarray  # float: smoothed speed toward the goal, units/tick
    age: np.ndarray  # int: ticks since the robot's rules last changed (its patience)
    stuck: np.ndarray  # bool: stuck at the last step (age >= patience, ema < stuck_speed)
    prev_stage: np.ndarray  # int: the corridor stage at the last step (-1: none yet)
    prev_at_goal: np.ndarray  # bool: at the goal at the last step
    pend_from: np.ndarray  # int: robot asked for rules and not answered yet (-1: none)
    pend_what: np.ndarray  # int: the block asked for (index into the request kinds)
    pend_tick: np.ndarray  # int: tick of that request
    teacher: np.ndarray  # int: robot whose rules were last adopted (-1: none)
    teacher_rv: np.ndarray  # int: that robot's rules version then (-1: none)
    gas_left: np.ndarray  # int: ticks of gas mode left (0: not in gas mode)
    saved_rr: np.ndarray  # float (N, block): the robot-robot block saved by gas mode
    saved_fr: np.ndarray  # float: the friction saved by gas mode
    gas_used: np.ndarray  # bool: gas mode was used
    adopted_tick: np.ndarray  # int: tick rules were last adopted (-1: never)
    prev_mu: np.ndarray  # float: mutation rate at the last step
    bad_mu: np.ndarray  # float: a mutation rate warned against (-1: none)
    bad_until: np.ndarray  # int: the warning holds until this tick (-1: none)
    initial_mu: np.ndarray  # float: mutation rate at the start
    prev_nbrs: np.ndarray  # int: neighbours sensed at the last step (-1: none yet)
    prev_gs: np.ndarray  # float: speed toward the goal at the last step, units/tick
    drawn_rr: np.ndarray  # int counts (COUNTS), each with its *_changed twin
    drawn_rr_changed: np.ndarray
    drawn_or: np.ndarray
    drawn_or_changed: np.ndarray
    drawn_gr: np.ndarray
    drawn_gr_changed: np.ndarray
    replies: np.ndarray
    replies_changed: np.ndarray

    @classmethod
    def start(cls, n: int, block: int, mutation_rate: np.ndarray) -> LearnerArrays:
        """The state of ``n`` robots that have not learned yet; ``block``: genes per
        force block; ``mutation_rate (n,)`` their rates."""
        counts = {f"{k}{c}": np.zeros(n, np.int64) for k in COUNTS for c in ("", "_changed")}
        return cls(
            ema=np.zeros(n), age=np.zeros(n, np.int64), stuck=np.zeros(n, bool),
            prev_stage=np.full(n, -1, np.int64), prev_at_goal=np.zeros(n, bool),
            pend_from=np.full(n, -1, np.int64), pend_what=np.zeros(n, np.int64),
            pend_tick=np.zeros(n, np.int64), teacher=np.full(n, -1, np.int64),
            teacher_rv=np.full(n, -1, np.int64), gas_left=np.zeros(n, np.int64),
            saved_rr=np.zeros((n, block)), saved_fr=np.zeros(n), gas_used=np.zeros(n, bool),
            adopted_tick=np.full(n, -1, np.int64), prev_mu=mutation_rate.copy(),
            bad_mu=np.full(n, -1.0), bad_until=np.full(n, -1, np.int64),
            initial_mu=mutation_rate.copy(), prev_nbrs=np.full(n, -1, np.int64),
            prev_gs=np.zeros(n), **counts)

    def items(self):
        """``(name, array)`` pairs, as a dict's."""
        return [(f.name, getattr(self, f.name)) for f in fields(self)]

    def count(self, what: str, tried: np.ndarray, changed: np.ndarray) -> None:
        """Add one to count ``what`` (of COUNTS) where tried and to its ``*_changed``
        twin where the acted-by rules changed."""
        setattr(self, what, getattr(self, what) + tried)
        setattr(self, what + "_changed", getattr(self, what + "_changed") + changed)
