"""Benchmark of the batch engine against the reference mind step, side by side.

- training world (offline field, 40 robots, 90 obstacles, LJ, 2000 steps): compiled
  kernel on one thread, and in the same run the reference path (``world.perceive`` +
  ``agents.mind.mind_step`` + ``world.body``, plain numpy) over the same environments
  and the same first steps; the ratio compares the two on that common window;
- scale: 1,000 and 10,000 robots with 100 obstacles, robots on a jittered hexagonal
  lattice at spacing R in a world sized for them (constant density), one thread.
"""

from __future__ import annotations

import time

import numpy as np


def _engine(sc, envs, rules, mode="kernel"):
    from world.engine import BatchEngine

    return BatchEngine(sc, list(range(1, envs + 1)), rules, mode=mode)


def _timed_steps(eng, steps: int) -> float:
    t0 = time.perf_counter()
    for _ in range(steps):
        eng.step()
    return time.perf_counter() - t0


def lattice(n: int, spacing: float, rng: np.random.Generator) -> np.ndarray:
    """``(n, 2)`` points of a hexagonal lattice, jittered by 2% of the spacing."""
    side = int(np.ceil(np.sqrt(n * 2 / np.sqrt(3)))) + 1
    ii, jj = np.meshgrid(np.arange(side), np.arange(side))
    x = (ii + 0.5 * (jj % 2)) * spacing
    y = jj * spacing * np.sqrt(3) / 2
    pts = np.stack([x.ravel(), y.ravel()], axis=1)[:n]
    return pts + rng.normal(scale=0.02 * spacing, size=pts.shape) + spacing


def bench_engine(envs: int = 20, steps: int = 2000, ref_steps: int = 100,
                 scale=(1000, 10000), scale_steps: int = 50, threads: int = 1,
                 repeats: int = 3, report=print) -> dict:
    import numba

    from agents import params
    from world import scenario

    numba.set_num_threads(threads)
    sc = scenario.load("field", robots_count=40, obstacles_count=90, controller_law="lj",
                       world_steps=steps)
    rules = params.load("lj")
    n = sc.robots_count
    warm = _engine(sc, 1, rules)
    warm.step()  # compile (cached on disk after the first run)

    # Best of `repeats` full runs: the machine is shared, the minimum is the least noisy.
    t_window, t_full = np.inf, np.inf
    for _ in range(repeats):
        eng = _engine(sc, envs, rules)
        tw = _timed_steps(eng, ref_steps)
        t_window = min(t_window, tw)
        t_full = min(t_full, tw + _timed_steps(eng, steps - ref_steps))
    full_rate = envs * n * steps / t_full
    window_rate = envs * n * ref_steps / t_window
    report(f"kernel: {envs} envs x {n} robots x {steps} steps in {t_full:.2f} s (best of "
           f"{repeats}) = {full_rate / 1e6:.2f} M robot-steps/s")
    ref = _engine(sc, envs, rules, mode="reference")
    t_ref = _timed_steps(ref, ref_steps)
    ref_rate = envs * n * ref_steps / t_ref
    same = bool(np.array_equal(ref.pos, _replay_positions(sc, envs, rules, ref_steps)))
    report(f"reference: {envs} envs x {n} robots x {ref_steps} steps in {t_ref:.2f} s "
           f"= {ref_rate / 1e3:.1f} k robot-steps/s; kernel on the same window "
           f"{window_rate / 1e6:.2f} M/s; ratio {window_rate / ref_rate:.0f}x; "
           f"identical positions: {same}")
    out = {
        "threads": threads,
        "robots": n,
        "obstacles": sc.obstacles_count,
        "steps": steps,
        "envs": envs,
        "repeats": repeats,
        "robot_steps_per_s": full_rate,
        "window_steps": ref_steps,
        "window_robot_steps_per_s": window_rate,
        "reference_robot_steps_per_s": ref_rate,
        "ratio": window_rate / ref_rate,
        "reference_identical": same,
        "scale": [],
    }
    per_robot_40 = 1.0 / full_rate
    for big in scale:
        rate, sps = _scale_rate(big, scale_steps, rules)
        out["scale"].append({
            "robots": big, "obstacles": 100, "steps": scale_steps,
            "robot_steps_per_s": rate, "steps_per_s": sps,
            "cost_vs_40": (1.0 / rate) / per_robot_40,
        })
        report(f"scale: {big} robots x 100 obstacles: {sps:.0f} steps/s, "
               f"{rate / 1e6:.2f} M robot-steps/s, cost per robot-step "
               f"{(1.0 / rate) / per_robot_40:.2f}x that at 40 robots")
    return out


def _replay_positions(sc, envs, rules, steps):
    eng = _engine(sc, envs, rules)
    for _ in range(steps):
        eng.step()
    return eng.pos


def _scale_rate(n: int, steps: int, rules) -> tuple[float, float]:
    from world import scenario
    from world.engine import BatchEngine

    side = 50.0 * np.sqrt(n * np.sqrt(3) / 2) + 200.0
    sc = scenario.load("field", robots_count=n, obstacles_count=100, world_width=side,
                       world_height=side, robots_start_radius=0.5, obstacles_keep_out=0.0,
                       world_steps=steps + 10)
    eng = BatchEngine(sc, [7], rules)
    eng.pos[0] = lattice(n, sc.R, np.random.default_rng(7))
    eng.step()
    t = min(_timed_steps(eng, steps) for _ in range(3))
    return n * steps / t, steps / t
