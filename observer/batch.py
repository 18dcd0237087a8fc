"""Run many environments of one scenario on the batch engine and measure them."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from agents import rng
from observer.metrics import Accumulator, RunMetrics
from observer.stepping import Metrics, run_to_end
from world.engine import BatchEngine
from world.scenario import Scenario


def env_seeds(seed: int, runs: int) -> list[int]:
    """The seed of each run: a pure function of (seed, run index)."""
    return [rng.derive_seed(seed, k) for k in range(runs)]


def run_envs(
    scenario: Scenario,
    rules: np.ndarray,
    seeds: list[int],
    *,
    mode: str | None = None,
    progress: Callable[[int], None] | None = None,
    keep_series: bool = True,
) -> list[RunMetrics]:
    """Run one batch of environments to the end; ``progress(steps)`` after each step."""
    eng = BatchEngine(scenario, seeds, rules, mode=mode)
    acc = Accumulator(eng.B, eng.N)
    run_to_end(eng, Metrics(acc), progress=progress)
    out = acc.results()
    if not keep_series:
        for r in out:
            r.connectivity_series = r.connectivity_series[-1:]
            r.at_goal_series = r.at_goal_series[-1:]
    return out


def run_batch(
    scenario: Scenario,
    rules: np.ndarray,
    runs: int,
    seed: int,
    *,
    batch: int = 50,
    mode: str | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[RunMetrics]:
    """``runs`` environments in chunks of ``batch``; seeds from :func:`env_seeds`."""
    return run_seeds(scenario, rules, env_seeds(seed, runs), batch=batch, mode=mode,
                     progress=progress)


def run_seeds(
    scenario: Scenario,
    rules: np.ndarray,
    seeds: list[int],
    *,
    batch: int = 50,
    mode: str | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[RunMetrics]:
    """The environments of ``seeds``, in engines of at most ``batch`` at a time."""
    out: list[RunMetrics] = []
    for start in range(0, len(seeds), batch):
        out.extend(run_envs(scenario, rules, seeds[start : start + batch], mode=mode,
                            progress=progress))
    return out
