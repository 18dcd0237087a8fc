"""The shapes the thesis gives its evolved laws (§4.5, Figs 4.8-4.13), measured on ours.

For each parameter set: the robot-robot law's equilibrium (repulsive below, attractive
above: the text's 50, seed lines 712, 777), the distance below which ``Fmax_r`` is in
effect (the text: 35 Newtonian, 45 LJ; 712, 779), the distance from the obstacle's
centre below which ``Fmax_o`` is in effect (the LJ text: 14; 787), the Newtonian
``G_r`` beside the phase-transition constant ``G_t = Fmax R^p / (2 sqrt 3)``
(physicomimetics), which alleles sit on a bound, and the goal disc's capacity: the
robots a hexagonal lattice at the law's equilibrium spacing fits inside 4 R, beside the
robots that reach the 4 R disc in an empty field (no obstacles to lose any on the way).
All distances in world units (R = 50).
"""

from __future__ import annotations

import math

import numpy as np

from agents import laws
from agents.genome import LENNARD_JONES, NEWTONIAN
from agents.law_registry import spec_for
from observer.evolution import _env_seeds
from observer.fitness import Weights, penalty_terms
from observer.stepping import run_to_end
from world import scenario
from world.engine import BatchEngine

GRID = np.linspace(0.5, 150.0, 299_001)  # 0.0005-unit steps: far finer than any reading


def _below(r: np.ndarray, hit: np.ndarray) -> float | None:
    """The largest r of the first run of ``hit`` from the smallest r (None: never)."""
    if not hit[0]:
        return None
    stop = np.argmin(hit) if not hit.all() else hit.size
    return float(r[stop - 1])


def robot_shape(law: int, genome: np.ndarray, desired: float) -> dict:
    """Equilibrium and the Fmax_r onset of the robot-robot law."""
    g = np.asarray(genome, np.float64)
    fmax = g[spec_for(law).block - 1]
    f = laws.robot_robot(law, g, GRID, desired)
    if law == LENNARD_JONES:
        eq = desired * (2.0 * g[2] / g[1]) ** (1.0 / 6.0)  # 2 d q^12 = c q^6
    else:
        eq = desired  # the Newtonian law changes sign at R by construction
    out = {"equilibrium": float(eq), "fmax_r_below": _below(GRID, f >= fmax * (1 - 1e-12))}
    if law == NEWTONIAN:
        p = g[1]
        g_t = fmax * desired ** p / (2.0 * math.sqrt(3.0))
        out.update(g_r=float(g[0]), g_t=float(g_t), g_over_g_t=float(g[0] / g_t))
    return out


def obstacle_shape(law: int, genome: np.ndarray, radius: float, margin: float = 20.0) -> dict:
    """Where Fmax_o stops (distance from the obstacle's centre) and the sensing range."""
    g = np.asarray(genome, np.float64)
    block = spec_for(law).block
    fmax = g[2 * block - 1]
    sense = radius + margin
    r = GRID[GRID < sense]
    f = laws.obstacle_robot(law, g, r, sense, 0.0)
    below = _below(r, f >= fmax * (1 - 1e-12))
    return {"obstacle_radius": radius, "sense_range": sense, "fmax_o_below": below,
            "fmax_o_whole_range": below is not None and below >= float(r[-1])}


def on_bounds(law: int, genome: np.ndarray) -> list[str]:
    spec = spec_for(law)
    g = np.asarray(genome, np.float64)
    return [n for n, v, lo, hi in zip(spec.names, g, spec.low, spec.high)
            if abs(v - lo) < 1e-9 or abs(v - hi) < 1e-9]


def lattice_capacity(spacing: float, radius: float, offsets: int = 12) -> int:
    """The most points of a hexagonal lattice of ``spacing`` inside a disc of ``radius``
    over ``offsets`` x ``offsets`` placements of the disc's centre in the lattice's cell."""
    k = int(radius / spacing) + 3
    i, j = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1))
    x = spacing * (i + 0.5 * j)
    y = spacing * (math.sqrt(3.0) / 2.0) * j
    best = 0
    for a in np.linspace(0.0, 1.0, offsets, endpoint=False):
        for b in np.linspace(0.0, 1.0, offsets, endpoint=False):
            cx = spacing * (a + 0.5 * b)
            cy = spacing * (math.sqrt(3.0) / 2.0) * b
            best = max(best, int(((x - cx) ** 2 + (y - cy) ** 2 <= radius * radius).sum()))
    return best


def empty_field_reached(law_name: str, genome: np.ndarray, robots: int = 100,
                        seeds: tuple[int, ...] = (1, 2, 3, 4, 5)) -> dict:
    """Robots within 4 R of the goal at the end of Chapter 5's field without obstacles
    (``robots`` robots, 2000 steps): the disc's capacity for this law in practice."""
    sc = scenario.load("field", controller_law=law_name, robots_count=robots,
                       obstacles_count=0)
    eng = run_to_end(BatchEngine(sc, list(seeds), np.asarray(genome, np.float64)))
    got = eng.at_goal.sum(axis=1)
    return {"robots": robots, "runs": len(seeds), "reached_mean": float(got.mean()),
            "reached_min": int(got.min()), "reached_max": int(got.max())}


def shapes(law_name: str, genome: np.ndarray, obstacle_radius: float, desired: float = 50.0,
           reach: float = 4.0) -> dict:
    """Every shape of one parameter set (module doc)."""
    law = spec_for(law_name).law
    rr = robot_shape(law, genome, desired)
    return {**rr, **obstacle_shape(law, genome, obstacle_radius), "on_bounds":
            on_bounds(law, genome),
            "capacity_at_equilibrium": lattice_capacity(rr["equilibrium"], reach * desired),
            "capacity_at_r": lattice_capacity(desired, reach * desired),
            "empty_field": empty_field_reached(law_name, genome)}


def at_r(genome: np.ndarray) -> np.ndarray:
    """The LJ set with its robot-robot equilibrium moved to exactly R (2 d = c), the rest
    unchanged: ``d_r = c_r / 2``, or ``c_r = 2 d_r`` where that would leave d's bounds."""
    g = np.asarray(genome, np.float64).copy()
    lo, hi = spec_for("lj").low, spec_for("lj").high
    if g[1] / 2.0 >= lo[2]:
        g[2] = g[1] / 2.0
    else:
        g[1] = min(2.0 * g[2], hi[1])
    return g


def spacing_probe(law_name: str, genome: np.ndarray, provenance: dict, envs: int = 10) -> dict:
    """Eq 4.2's weighted terms (mean per environment) of the set and of :func:`at_r` of it
    on the set's own training world and environments (its evolve seed): can the fitness
    tell an equilibrium at R from the evolved one?"""
    over = dict(provenance.get("overrides") or {})
    over.pop("controller_law", None)
    sc = scenario.load(provenance.get("scenario") or "field", controller_law=law_name, **over)
    w = Weights(**(provenance.get("weights") or {}))
    seeds = _env_seeds(int(provenance.get("seed") or 1), envs)
    out = {"scenario": provenance.get("scenario"), "envs": envs}
    totals = []
    variants = (("evolved", np.asarray(genome, np.float64)), ("equilibrium_at_r", at_r(genome)))
    for name, g in variants:
        t = penalty_terms(BatchEngine(sc, seeds, g))
        terms = {"collision": w.collision * t["collision"] / t["permitted"],
                 "cohesion": w.cohesion * t["cohesion"] / t["permitted"],
                 "notreach": w.notreach * t["notreach"] / t["permitted"]}
        total = sum(terms.values())
        totals.append(total)
        out[name] = {**{k: float(v.mean()) for k, v in terms.items()},
                     "penalty": float(total.mean()),
                     "penalty_se": float(total.std(ddof=1) / math.sqrt(envs)),
                     "equilibrium": robot_shape(LENNARD_JONES, g, sc.R)["equilibrium"]}
    d = totals[1] - totals[0]  # paired: the same environments
    out["at_r_minus_evolved"] = {"difference": float(d.mean()),
                                 "se": float(d.std(ddof=1) / math.sqrt(envs)),
                                 "worse_envs": int((d > 0).sum()),
                                 "better_envs": int((d < 0).sum())}
    return out
