"""Run the online curves through real processes: a world, one agent process per robot.

``run_curve_distributed`` takes the task and returns the dict of
``observer.experiments.online.run_curve``, so a figure can be produced either way and
compared; ``run_figure_distributed`` is ``run_figure`` through processes: the same
experiment of the layer (``figure_experiment``), run by ``curve_runs_distributed``. One
run at a time (N agent processes share the cores), so the evaluator is the serial one.
"""

from __future__ import annotations

import asyncio
import tempfile
import time
from pathlib import Path

import numpy as np

from agents.learner import HETEROGENEOUS_RATES
from agents.mind_config import allow_for_children
from agents.protocol.transport import free_port
from daedalus.launcher import Launcher
from daedalus.security import credentials
from observer.evaluators import SerialEvaluator
from observer.experiments import layer
from observer.experiments.online import (
    FIGURES,
    _learner_name,
    curve_setup,
    figure_experiment,
    figure_rows,
    rules_provenance,
)
from observer.metrics import from_record
from world.online import start_rules
from world.process import World, WorldOptions
from world.record import read


async def _one_run(sc, setup, seed: int, run_dir: Path):
    """One world and its agents to the end of the run; the world's ``WorldStats``."""
    rules, rates = start_rules(sc, setup, seed)
    listen = f"tcp/127.0.0.1:{free_port()}"
    run = f"x{seed % 10**8}"
    # Secured as daedalus run is: only this process's agents join.
    creds = credentials.create(run_dir, run, range(sc.robots_count), listen=listen)
    world = World(WorldOptions(scenario=sc, run=run, seed=seed, rules=rules,
                               mutation_rates=rates, learner=setup.learner, listen=listen,
                               expected=sc.robots_count, join_timeout=180.0, deadline=5.0,
                               run_dir=run_dir, security=creds.security,
                               zenoh_kwargs={"config_file": str(creds.router_config)}))
    task = asyncio.ensure_future(world.run_async())
    ready = asyncio.ensure_future(world.ready.wait())
    await asyncio.wait({task, ready}, return_when=asyncio.FIRST_COMPLETED)
    if task.done():
        ready.cancel()
        return task.result()  # the world failed to start: raise its error
    la = Launcher(list(range(sc.robots_count)), listen, run, credentials=creds)
    await la.start()
    try:
        return await asyncio.wait_for(asyncio.shield(task), timeout=3600)
    except asyncio.TimeoutError:
        world.request_stop("timeout")
        return await asyncio.wait_for(task, timeout=60)
    finally:
        if not await la.wait(30):
            await la.stop()


def run_curve_distributed(task: tuple) -> dict:
    """``task = (curve, seeds, steps, robots)`` as in ``run_curve``, through processes.

    ``ticks`` is the longest run's tick count from its world's stats, as ``run_curve``'s
    is the batch engine's lockstep tick (its environments run until the last is done);
    ``ticks_per_run`` has every run's."""
    curve, seeds, steps, robots = task
    if curve.plugin:  # the user named this learner: the agent processes started here may use it
        allow_for_children(curve.plugin)
    sc, setup = curve_setup(curve, steps, robots)
    stages, rates = sc.world_stages, list(HETEROGENEOUS_RATES)
    surv = np.zeros((len(seeds), stages))
    dmg = np.zeros_like(surv)
    by_rate = np.zeros((len(seeds), stages + 1, len(rates)), np.int64)
    by_group = np.zeros_like(by_rate)
    exchanges = 0
    ticks: list[int] = []
    t0 = time.monotonic()
    for k, seed in enumerate(seeds):
        with tempfile.TemporaryDirectory(prefix="daedalus-online-") as tmp:
            stats = asyncio.run(_one_run(sc, setup, int(seed), Path(tmp)))
            rec = read(Path(tmp))
        ticks.append(int(stats.ticks))
        m = from_record(rec)
        surv[k, :len(m.survivors)] = m.survivors[:stages]
        dmg[k, :len(m.damaged_survivors)] = m.damaged_survivors[:stages]
        start = start_rules(sc, setup, int(seed))[1]
        for j, r in enumerate(rates):
            by_rate[k, 0, j] = by_group[k, 0, j] = int(np.isclose(start, r).sum())
        for t in rec.ticks:
            exchanges += len(t.get("exchanges", []))
            for s, _v, _d in t.get("closed", []):
                flags = np.frombuffer(t["flags"], np.uint8)
                arrived = (flags & 8).astype(bool)
                mu = np.frombuffer(t["mu"], np.float64)
                for j, r in enumerate(rates):
                    by_rate[k, s + 1, j] = int((arrived & np.isclose(mu, r)).sum())
                    by_group[k, s + 1, j] = int((arrived & np.isclose(start, r)).sum())
    return {"label": curve.label, "learner": _learner_name(curve), "survivors": surv,
            "rules": curve.rules,
            "rules_provenance": rules_provenance(sc.controller_law, curve.rules),
            "damaged": dmg, "by_rate": by_rate,
            "by_group": by_group, "exchanges": exchanges, "robots": sc.robots_count,
            "seconds": time.monotonic() - t0, "ticks": max(ticks, default=0),
            "ticks_per_run": ticks}


def curve_runs_distributed(curve, seeds: list[int], steps: int | None = None,
                           robots: int | None = None) -> dict:
    """The experiment layer's ``run``: :func:`run_curve_distributed` on those seeds."""
    return run_curve_distributed((curve, seeds, steps, robots))


def run_figure_distributed(figure: str, runs: int, seed: int, steps: int | None = None,
                           robots: int | None = None, curves=None, progress=None
                           ) -> list[dict]:
    """``run_figure`` through processes: every curve of the figure (or ``curves``, from
    ``figure_curves``: learner options, a user's learner, ...) on the same ``runs``
    environment seeds, one run after another; the rows ``summarise`` makes."""
    curves = FIGURES[figure] if curves is None else curves
    exp = figure_experiment(figure, curves, runs, seed, steps, robots,
                            run=curve_runs_distributed)
    return figure_rows(figure, layer.run(exp, SerialEvaluator(), progress))
