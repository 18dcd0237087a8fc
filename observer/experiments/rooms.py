"""DAEDALUS in rooms (thesis §9.3): offline rules, DAEDALUS, DAEDALUS + gas.

The ``rooms`` scenario (docs/worlds.md): 60 robots start in the bottom-left room of a
5 x 2 grid of rooms joined by doors off the straight line to the goal, which lies in
the last column. Each curve runs on the same environments (paired seeds):

- ``offline rules``: the shipped rules, no learner (Fig 7.2's NO DAEDALUS);
- ``DAEDALUS``: Fig 7.2's DAEDALUS 5% ("receive": stuck robots ask neighbours for
  rules) with the learner's defaults (docs/physics.md, "Readings of the text");
- ``DAEDALUS + gas``: the same with the gas-like escape of §9.3 (a robot stuck alone
  turns gas for a while).

Measured per run: *survivors*, the robots at the goal (within its radius) when the
field's time ends, and the *clean* ones among them, that never touched a wall or an
obstacle (walls, like the thesis' obstacles, are not solid: a robot pushed through one
is counted as collided, "damaged", and goes on); *rooms*, how many robots ever entered
each room (a room is the ``room x room`` square holding the robot's centre, numbered
``row * columns + column`` from the bottom-left); *time to goal*, the first tick a robot
was at the goal (the run's first arrival, and the mean over the robots that arrived);
*collided*, robots that touched an obstacle or a wall; *crossings*, each time a robot
changed rooms, whether its step passed through a door or through a wall (the path came
within the wall's half thickness of its axis): wall following, measured. Curves are compared to
``offline rules`` by the paired difference over seeds with its standard error
(sd / sqrt(runs)).
"""

from __future__ import annotations

import time
from functools import partial

import numba
import numpy as np

from agents import params
from observer.experiments.layer import Experiment, mean_se, paired, run
from observer.experiments.online import Curve
from observer.stepping import Reporter, run_to_end
from world import scenario
from world.medium import wall_blocks
from world.online import OnlineEngine, OnlineSetup

CURVES = (
    Curve("offline rules"),
    Curve("DAEDALUS", "receive", 0.05),
    Curve("DAEDALUS + gas", "receive", 0.05, switches=("gas",)),
)
BASELINE = "offline rules"
ROOM = 400.0  # side of a room of the rooms scenario, units


def setup(curve: Curve, scenario_name: str, steps: int | None, robots: int | None):
    """``(scenario, OnlineSetup)``: as Fig 7.2's curves, in ``scenario_name``."""
    over = {}
    if steps:
        over["world_steps"] = steps
    if robots:
        over["robots_count"] = robots
    sc = scenario.load(scenario_name, **over)
    base = params.load(sc.controller_law, curve.rules)
    init = 0.01 if curve.learner != "none" else 0.0
    return sc, OnlineSetup(base, curve.learner_config(), curve.scheme, init)


def room_index(pos: np.ndarray, sc, room: float = ROOM) -> np.ndarray:
    """``(...)`` room number of positions ``(..., 2)``: ``row * columns + column``."""
    cols = max(1, int(round(sc.world_width / room)))
    rows = max(1, int(round(sc.world_height / room)))
    c = np.clip(np.floor(pos[..., 0] / room), 0, cols - 1).astype(np.int64)
    r = np.clip(np.floor(pos[..., 1] / room), 0, rows - 1).astype(np.int64)
    return r * cols + c


class _RoomsWatch(Reporter):
    """Per robot of one batch, step by step: the rooms it entered ``(B, N, rooms)``,
    its first tick at the goal (-1: never), whether it ever touched a wall or an
    obstacle; per run the room changes by a door and through a wall; every
    ``keep_every``-th tick's positions (0: none)."""

    def __init__(self, oe, sc, keep_every: int) -> None:
        b, n = oe.B, oe.N
        self.oe, self.sc, self.keep_every = oe, sc, keep_every
        n_rooms = room_index(np.array([sc.world_width, sc.world_height]) - 1e-9, sc) + 1
        self.entered = np.zeros((b, n, int(n_rooms)), bool)
        self.first = np.full((b, n), -1, np.int64)
        self.collided = np.zeros((b, n), bool)
        self.kept: list[np.ndarray] = []
        self.ix = np.arange(b)[:, None], np.arange(n)[None, :]
        self.room = room_index(oe.eng.pos, sc)
        self.entered[(*self.ix, self.room)] = True
        self.by_door = np.zeros(b, np.int64)
        self.by_wall = np.zeros(b, np.int64)
        self.walls, self.half = oe.eng.walls, oe.eng.wall_half  # (B, W, 4), (B, W)

    def before(self, live) -> None:
        self.old = self.oe.eng.pos[..., :2].copy()

    def after(self, res, live) -> None:
        pos = self.oe.eng.pos
        new_room = room_index(pos, self.sc)
        moved = (new_room != self.room) & live[:, None]
        if moved.any():
            e, i = np.nonzero(moved)
            through = _through_wall(self.old[e, i], pos[e, i, :2], self.walls[e],
                                    self.half[e])
            np.add.at(self.by_wall, e[through], 1)
            np.add.at(self.by_door, e[~through], 1)
        self.room = new_room
        self.entered[(*self.ix, self.room)] |= live[:, None]
        arrive = res.at_goal & (self.first < 0) & live[:, None]
        self.first[arrive] = res.tick
        self.collided |= res.inside & live[:, None]
        if self.keep_every and res.tick % self.keep_every == 0:
            self.kept.append(pos[..., :2].copy())


def run_curve(task: tuple) -> dict:
    """``task = (curve, seeds, steps, robots, scenario_name, keep_every)``: one curve on
    those environments (picklable). ``keep_every`` > 0 also returns the positions of
    every ``keep_every``-th tick (``(T, B, N, 2)``) for pictures."""
    curve, seeds, steps, robots, name, keep_every = task
    numba.set_num_threads(1)
    t0 = time.monotonic()
    sc, st = setup(curve, name, steps, robots)
    oe = OnlineEngine(sc, seeds, st)
    n = oe.N
    w = _RoomsWatch(oe, sc, keep_every)
    run_to_end(oe, w)
    by_door, by_wall, entered, first, collided, kept = (w.by_door, w.by_wall, w.entered,
                                                        w.first, w.collided, w.kept)
    at_end = oe.eng.at_goal & oe.eng.active  # (B, N)
    survivors = at_end.sum(axis=1)
    clean = (at_end & ~collided).sum(axis=1)  # arrived without touching a wall or obstacle
    arrived = first >= 0
    with np.errstate(invalid="ignore"):
        mean_t = np.where(arrived.any(axis=1),
                          np.where(arrived, first, 0).sum(axis=1) / np.maximum(
                              arrived.sum(axis=1), 1), np.nan)
    first_t = np.where(arrived.any(axis=1), np.where(arrived, first, np.iinfo(np.int64).max)
                       .min(axis=1), -1)
    return {"label": curve.label, "survivors": survivors, "clean": clean,
            "by_door": by_door, "by_wall": by_wall,
            "rooms": entered.sum(axis=1),
            "first_arrival": first_t, "mean_arrival": mean_t,
            "collided": collided.sum(axis=1), "robots": n, "steps": sc.world_steps,
            "seconds": time.monotonic() - t0,
            "positions": np.stack(kept) if kept else None}


def _through_wall(a: np.ndarray, b: np.ndarray, walls: np.ndarray,
                  half: np.ndarray) -> np.ndarray:
    """``(K,)`` True where the step a -> b (``(K, 2)``) passed through a wall: the path
    came within a wall's half thickness of its axis (``world.medium.wall_blocks``) with
    walls ``(K, W, 4)``, half ``(K, W)``; else the robot changed rooms by a door."""
    if walls.shape[1] == 0:
        return np.zeros(len(a), bool)
    hit = wall_blocks(a[:, None, :], b[:, None, :], walls[..., 0:2], walls[..., 2:4], half)
    return hit.any(axis=1)


def summarise(parts: list[dict]) -> dict:
    """One curve's row from its chunks: means with standard errors, runs in seed order."""
    cat = {k: np.concatenate([p[k] for p in parts]) for k in
           ("survivors", "clean", "rooms", "first_arrival", "mean_arrival", "collided",
            "by_door", "by_wall")}
    runs = int(cat["survivors"].shape[0])
    s, s_se = mean_se(cat["survivors"])
    first = np.where(cat["first_arrival"] >= 0, cat["first_arrival"], np.nan).astype(float)
    f, f_se = mean_se(first)
    m, m_se = mean_se(cat["mean_arrival"])
    c, c_se = mean_se(cat["collided"])
    k, k_se = mean_se(cat["clean"])
    door, door_se = mean_se(cat["by_door"])
    wall, wall_se = mean_se(cat["by_wall"])
    total = cat["by_door"].sum() + cat["by_wall"].sum()
    rooms = cat["rooms"].astype(np.float64)
    room_se = (rooms.std(axis=0, ddof=1) / np.sqrt(runs)) if runs > 1 else np.full(
        rooms.shape[1], np.nan)
    return {
        "label": parts[0]["label"], "runs": runs, "robots": parts[0]["robots"],
        "steps": parts[0]["steps"], "survivors": s, "se": s_se,
        "clean_survivors": k, "clean_survivors_se": k_se,
        "door_crossings": door, "door_crossings_se": door_se,
        "wall_crossings": wall, "wall_crossings_se": wall_se,
        "door_share_pct": float(100.0 * cat["by_door"].sum() / total) if total else None,
        "rooms_entered": rooms.mean(axis=0).tolist(),
        "rooms_se": [None if not np.isfinite(v) else float(v) for v in room_se],
        "first_arrival": f, "first_arrival_se": f_se,
        "runs_with_arrival": int(np.isfinite(first).sum()),
        "mean_arrival": m, "mean_arrival_se": m_se, "collided": c, "collided_se": c_se,
        "survivors_runs": cat["survivors"].tolist(),
        "clean_runs": cat["clean"].tolist(),
        "seconds": round(sum(p["seconds"] for p in parts), 1),
    }


def add_paired(rows: list[dict]) -> list[dict]:
    """Each curve's survivors minus the baseline's on the same seeds, with its SE."""
    base = next((r for r in rows if r["label"] == BASELINE), None)
    for r in rows:
        if base is None or r is base:
            continue
        d = paired(r["survivors_runs"], base["survivors_runs"])
        dc = paired(r["clean_runs"], base["clean_runs"])
        r.update(paired_difference=d["difference"], paired_se=d["se"], baseline=BASELINE,
                 better_runs=d["better_runs"], worse_runs=d["worse_runs"],
                 paired_clean_difference=dc["difference"], paired_clean_se=dc["se"])
    return rows


def curve_runs(curve: Curve, seeds: list[int], steps: int | None = None,
               robots: int | None = None, scenario_name: str = "rooms") -> dict:
    """The experiment layer's ``run``: :func:`run_curve` on those seeds, no pictures."""
    return run_curve((curve, seeds, steps, robots, scenario_name, 0))


def run_rooms(runs: int, seed: int, evaluator, steps: int | None = None,
              robots: int | None = None, scenario_name: str = "rooms", progress=None,
              curves=CURVES) -> list[dict]:
    """Every curve on the same ``runs`` seeds, through the experiment layer; rows as
    :func:`summarise` + paired; ``progress(line)`` per finished chunk."""
    exp = Experiment("rooms", partial(curve_runs, steps=steps, robots=robots,
                                      scenario_name=scenario_name),
                     curves, metrics=("survivors", "clean"), baseline=BASELINE, runs=runs,
                     seed=seed)
    result = run(exp, evaluator, progress)
    return add_paired([summarise(parts) for parts in result.chunks.values()])
