"""What an observer shows: static world info and one frame per tick, from either source.

Live (the world's telemetry over Zenoh) and replay (a run record) both produce these
two objects, so the dashboard renders them the same way. The observer only watches:
nothing here is ever sent back to the world.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FLAG_INSIDE, FLAG_HIT, FLAG_AT_GOAL, FLAG_ACTIVE, FLAG_DAMAGED, FLAG_JOINED = 1, 2, 4, 8, 16, 32
# The agent table's columns, in the order keys 1-7 pick them (here, not in the dashboard,
# so the command line can offer them as choices without importing rich).
SORT_COLUMNS = ("id", "worthiness", "mutation", "stage", "collided", "stuck", "rules")


@dataclass
class WorldInfo:
    """Static facts of a run. Arrays: obstacles ``(M, D)``, radii ``(M,)``, goals ``(S, D)``;
    extent ``(D,)`` of one stage (the corridor's stages are laid out along x)."""

    run: str
    scenario: str
    n: int
    dim: int
    extent: np.ndarray
    stages: int
    obstacles: np.ndarray
    radii: np.ndarray
    goals: np.ndarray
    desired: float  # R
    sensor_range: float  # units
    goal_radius: float  # units
    walls: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # (W, 4) x1 y1 x2 y2
    wall_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (W,) half thickness
    security: str = ""  # how the run is secured (open, usrpwd+ACL, ...); "" unknown


@dataclass
class Frame:
    """One tick as seen by an observer. Per-robot arrays have shape ``(N,)`` (pos ``(N, D)``)."""

    tick: int
    state: str
    rate: float  # ticks per second (live) or replay speed-adjusted
    pos: np.ndarray
    flags: np.ndarray  # uint8 bits FLAG_*
    stage: np.ndarray
    lcc: int
    worthiness: np.ndarray
    mutation_rate: np.ndarray
    rules_version: np.ndarray
    stuck: np.ndarray
    joined: np.ndarray
    ever_joined: np.ndarray
    invalid: dict = field(default_factory=dict)
    deaths: int = 0
    rejoins: int = 0
    survivors: list = field(default_factory=list)  # robots reaching each closed goal
    exchanges: int = 0  # rule messages delivered so far

    def flag(self, bit: int) -> np.ndarray:
        return (self.flags & bit).astype(bool)

    @property
    def at_goal_pct(self) -> float:
        active = self.flag(FLAG_ACTIVE)
        return 100.0 * float((self.flag(FLAG_AT_GOAL) & active).sum()) / max(1, self.flags.size)

    @property
    def collided(self) -> int:
        return int(self.flag(FLAG_DAMAGED).sum())


def info_from_header(h: dict) -> WorldInfo:
    """WorldInfo from a record header (``world.record``) or the world's info reply."""
    sc = h["scenario"]  # nested {section: {key: value}} (Scenario.to_dict)
    n, dim = int(h["n"]), int(h["dim"])
    w, rb, g = sc["world"], sc["robots"], sc["goal"]
    ext = [w["width"], w["height"], w.get("depth", 1.0)]
    r = float(rb["desired_distance"])
    rng, reach, stages, name = rb["sensor_range"], g["reach"], w["stages"], w["name"]
    return WorldInfo(
        run=str(h.get("run", "")), scenario=str(name), n=n, dim=dim,
        extent=np.array(ext[:dim], np.float64), stages=int(stages),
        obstacles=np.frombuffer(h["obstacles"], "<f8").reshape(-1, dim),
        radii=np.frombuffer(h["radii"], "<f8"),
        goals=np.frombuffer(h["goals"], "<f8").reshape(-1, dim),
        desired=float(r), sensor_range=float(rng) * float(r), goal_radius=float(reach) * float(r),
        walls=np.frombuffer(h.get("walls") or b"", "<f8").reshape(-1, 4),
        wall_radius=np.frombuffer(h.get("wall_radius") or b"", "<f8"),
        security=str(h.get("security") or ""))


def _u8(raw, n):
    return np.frombuffer(raw, np.uint8) if raw else np.zeros(n, np.uint8)


def frame_from_tick(t: dict, n: int, dim: int, state: str = "replay", rate: float = 0.0,
                    survivors=None, exchanges: int = 0, deaths: int = 0,
                    rejoins: int = 0) -> Frame:
    """A Frame from a record tick frame."""
    flags = _u8(t["flags"], n)
    joined = (flags & FLAG_JOINED).astype(bool)
    return Frame(
        tick=int(t["tick"]), state=state, rate=rate,
        pos=np.frombuffer(t["pos"], "<f8").reshape(n, dim), flags=flags,
        stage=np.frombuffer(t["stage"], "<i4"), lcc=int(t["lcc"]),
        worthiness=np.frombuffer(t["w"], "<f8"), mutation_rate=np.frombuffer(t["mu"], "<f8"),
        rules_version=np.frombuffer(t["rv"], "<i4"), stuck=_u8(t.get("stuck"), n).astype(bool),
        joined=joined, ever_joined=joined, survivors=list(survivors or []),
        exchanges=exchanges, deaths=deaths, rejoins=rejoins)


def frame_from_telemetry(m: dict) -> Frame:
    """A Frame from the world's telemetry map (``world.process.World._telemetry``)."""
    n, dim = int(m["n"]), int(m["dim"])
    return Frame(
        tick=int(m["tick"]), state=str(m["state"]), rate=float(m["rate"]),
        pos=np.frombuffer(m["pos"], "<f8").reshape(n, dim), flags=_u8(m["flags"], n),
        stage=np.frombuffer(m["stage"], "<i4"), lcc=int(m["lcc"]),
        worthiness=np.frombuffer(m["w"], "<f8"), mutation_rate=np.frombuffer(m["mu"], "<f8"),
        rules_version=np.frombuffer(m["rv"], "<i4"), stuck=_u8(m["stuck"], n).astype(bool),
        joined=_u8(m["joined"], n).astype(bool), ever_joined=_u8(m["ever"], n).astype(bool),
        invalid=dict(m.get("invalid", {})), deaths=int(m.get("deaths", 0)),
        rejoins=int(m.get("rejoins", 0)), survivors=list(m.get("survivors", [])),
        exchanges=int(m.get("exchanges_total", 0)))
