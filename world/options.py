"""A world's options and its run counters (``world.process.World`` runs with them)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from world.scenario import Scenario

# What every output of an open run says (the world's log, dashboards, the summary).
OPEN_WARNING = "open: any local process can join and command this run"


@dataclass
class WorldOptions:
    """How to run the world. ``rules``: ``(N, G)`` initial rules per robot;
    ``mutation_rates``: ``(N,)``; ``deadline``: seconds a lockstep tick waits for
    stragglers; ``rate``: ticks per second in real-time mode (None = lockstep);
    ``expected``: agents to wait for before tick 0 (``join_timeout`` seconds at most);
    ``bare``: benchmark floor (no physics, no perception, empty messages)."""

    scenario: Scenario
    run: str
    seed: int
    rules: np.ndarray
    listen: str | None = None
    connect: str | None = None
    expected: int = 0
    join_timeout: float = 60.0
    deadline: float = 2.0
    rate: float | None = None
    max_ticks: int | None = None
    run_dir: Path | None = None
    mutation_rates: np.ndarray | None = None
    learner: object | None = None
    bare: bool = False
    silence_timeout: float = 3.0
    # Seconds a joined agent may stay silent (and MAX_MISSED ticks) before the world
    # records its death itself: Zenoh's lease alone misses deaths when many links are cut
    # at once (docs/distributed.md, "Failure detection").
    death_after: float = 10.0
    # seconds a running world with robots of its own goes on after its last agent left
    # (they may rejoin meanwhile); then it ends, "abandoned" (0: never)
    abandoned_after: float = 30.0
    resume: bool = False  # continue the run in run_dir from its checkpoint
    checkpoint_every: float = 1.0  # seconds between world checkpoints (0: none)
    zenoh_kwargs: dict = field(default_factory=dict)
    # How the run is secured, as the header, dashboards and summary say it: "open",
    # "usrpwd+ACL", "usrpwd+ACL+TLS" (daedalus.security), or "as configured" (a
    # Zenoh config of the operator's own).
    security: str = "open"
    # Zenoh sessions to size the embedded router's receive runtime for (0: one per robot
    # plus observers; hosts of K robots need only N / K + 8).
    sessions: int = 0


@dataclass
class WorldStats:
    """Counters of a run, reported in the summary."""

    ticks: int = 0
    joins: int = 0
    rejoins: int = 0
    deaths: int = 0
    coasted: int = 0
    late: int = 0
    invalid: dict = field(default_factory=dict)
    state: str = "waiting"
    started: float = 0.0
    finished: float = 0.0
    first_tick_at: float = 0.0  # wall clock (epoch s) when the first tick began
    tick_rate: float = 0.0
    complete: int = 0  # ticks in which every joined agent's action arrived in time
    overruns: int = 0  # real time: ticks whose own work outlasted the period

    @property
    def mean_tick_rate(self) -> float:
        wall = self.finished - self.started
        return self.ticks / wall if wall > 0 and self.started else 0.0

    @property
    def invalid_total(self) -> int:
        return sum(self.invalid.values())
