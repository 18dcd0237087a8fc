"""Run the online curves through real processes: a world, one agent process per robot.

Same inputs and outputs as ``observer.experiments.online.run_curve``, so a figure can be
produced either way and compared; one run at a time (N agent processes share the cores).
"""

from __future__ import annotations

import asyncio
import tempfile
import time
from pathlib import Path

import numpy as np

from agents.learner import HETEROGENEOUS_RATES


async def _one_run(sc, setup, seed: int, run_dir: Path) -> None:
    from agents.protocol.transport import free_port
    from daedalus.launcher import Launcher
    from world.online import start_rules
    from world.process import World, WorldOptions

    rules, rates = start_rules(sc, setup, seed)
    listen = f"tcp/127.0.0.1:{free_port()}"
    run = f"x{seed % 10**8}"
    world = World(WorldOptions(scenario=sc, run=run, seed=seed, rules=rules,
                               mutation_rates=rates, learner=setup.learner, listen=listen,
                               expected=sc.robots_count, join_timeout=180.0, deadline=5.0,
                               run_dir=run_dir))
    task = asyncio.ensure_future(world.run_async())
    await asyncio.wait({task, asyncio.ensure_future(world.ready.wait())},
                       return_when=asyncio.FIRST_COMPLETED)
    la = Launcher(list(range(sc.robots_count)), listen, run)
    await la.start()
    try:
        await asyncio.wait_for(asyncio.shield(task), timeout=3600)
    except asyncio.TimeoutError:
        world.request_stop("timeout")
        await task
    finally:
        if not await la.wait(30):
            await la.stop()


def run_curve_distributed(task: tuple) -> dict:
    """``task = (curve, seeds, steps, robots)`` as in ``run_curve``, through processes."""
    from observer.experiments.online import curve_setup
    from observer.metrics import from_record
    from world.online import start_rules
    from world.record import read

    curve, seeds, steps, robots = task
    sc, setup = curve_setup(curve, steps, robots)
    stages, rates = sc.world_stages, list(HETEROGENEOUS_RATES)
    surv = np.zeros((len(seeds), stages))
    dmg = np.zeros_like(surv)
    by_rate = np.zeros((len(seeds), stages + 1, len(rates)), np.int64)
    by_group = np.zeros_like(by_rate)
    exchanges = 0
    t0 = time.monotonic()
    for k, seed in enumerate(seeds):
        with tempfile.TemporaryDirectory(prefix="daedalus-online-") as tmp:
            asyncio.run(_one_run(sc, setup, int(seed), Path(tmp)))
            rec = read(Path(tmp))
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
    return {"label": curve.label, "survivors": surv, "damaged": dmg, "by_rate": by_rate,
            "by_group": by_group, "exchanges": exchanges, "robots": sc.robots_count,
            "seconds": time.monotonic() - t0, "ticks": 0}


class DistributedEvaluator:
    """An evaluator whose ``map`` runs online curves through real processes, serially."""

    name = "distributed"
    workers = 1

    def map(self, fn, tasks):
        return [run_curve_distributed(t) for t in tasks]

    def close(self) -> None:
        pass
