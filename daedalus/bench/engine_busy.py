"""``daedalus bench engine``'s rows beside load: the engine's own choice of step
(``kernel_step="auto"``, world.kernel.choice) against the one-thread fused step, quiet
and beside one busy loop that the bench starts on one core and stops.

A row per lattice of the scale rows (one environment, 1,000 to 10,000 robots, where
auto may take the wide step) and one for the training field's batch of environments
(where auto may run the fused step over every thread); beside both, that step on every
thread forced (the wide step, or the fused step over the environments), which auto
measures against. Each window is about two
seconds of quiet stepping (its step count from the quiet scale row), long enough that
auto's measurements (a trial when it starts, rechecks after) are inside what is timed:
their cost is part of auto's rate. The two sides alternate in every repeat, on fresh
engines from the same state, and end on the same positions (compared by digest).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import subprocess
import sys
import time

import numpy as np

WINDOW_S = 2.0  # s of quiet stepping per window (the default)
MIN_STEPS = 20
# busy until its parent is gone: a bench killed outright (kill -9, a test's timeout)
# leaves no loop behind, since the loop's parent then changes
BUSY_LOOP = "import os, sys\nparent = int(sys.argv[1])\nwhile os.getppid() == parent:\n    pass"


@contextlib.contextmanager
def busy_core():
    """One busy Python loop pinned to the machine's last core while the block runs."""
    cores = sorted(os.sched_getaffinity(0))

    def pin() -> None:
        os.sched_setaffinity(0, {cores[-1]})

    proc = subprocess.Popen([sys.executable, "-c", BUSY_LOOP, str(os.getpid())],
                            preexec_fn=pin, stdin=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(0.2)  # on its core before the first window
        yield proc
    finally:
        proc.kill()
        proc.wait(timeout=10)


def _window(make, steps: int, threads: int) -> dict:
    """A fresh engine from ``make()`` on ``threads`` threads: one untimed step, then
    ``steps`` timed ones; the rate, the choice auto kept and the final digest."""
    import numba

    numba.set_num_threads(threads)
    eng = make()
    eng.step()
    t0 = time.perf_counter()
    for _ in range(steps):
        eng.step()
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "steps_per_s": steps / seconds,
            "choice": eng.kernel_choice(),
            "final": hashlib.sha256(eng.pos.tobytes()).hexdigest()}


def _pair(label: str, make, steps: int, repeats: int, every: int, report) -> dict:
    """The fused step on one thread, auto on ``every`` threads and the step on every
    thread forced (what auto measures against), alternated in each repeat."""
    runs = {"fused": [], "auto": [], "forced": []}
    for _ in range(repeats):
        runs["fused"].append(_window(make["fused"], steps, 1))
        runs["auto"].append(_window(make["auto"], steps, every))
        runs["forced"].append(_window(make["forced"], steps, every))
    best = {k: max(w["steps_per_s"] for w in v) for k, v in runs.items()}
    kept = [w["choice"]["kept"] if w["choice"] else "the fused step" for w in runs["auto"]]
    report(f"  {label}: fused, one thread {best['fused']:.0f} steps/s; auto on {every} "
           f"threads {best['auto']:.0f} ({best['auto'] / best['fused']:.2f}x), kept "
           f"{', '.join(kept)}; every thread forced {best['forced']:.0f} "
           f"({best['forced'] / best['fused']:.2f}x)")
    finals = [{w["final"] for w in ws} for ws in zip(*runs.values())]
    return {"steps": steps, "fused_steps_per_s": best["fused"],
            "auto_steps_per_s": best["auto"], "forced_steps_per_s": best["forced"],
            "auto_vs_fused": best["auto"] / best["fused"],
            "forced_vs_fused": best["forced"] / best["fused"], "auto_kept": kept,
            "auto_trials": [w["choice"]["trials"] if w["choice"] else 0
                            for w in runs["auto"]],
            "identical": all(len(f) == 1 for f in finals),
            **{f"{k}_repeats": [_public(w) for w in v] for k, v in runs.items()}}


def _public(w: dict) -> dict:
    return {k: v for k, v in w.items() if k != "final"}


def busy_rows(setup, scale_rows: list[dict], field_rate: float, report,
              window_s: float = WINDOW_S) -> dict:
    """The quiet and the busy rows: ``{"busy_core": int, "rows": [{"what", "robots",
    "envs", "quiet": pair, "busy": pair}]}``; ``field_rate``: the field batch's
    steps/s on one thread; ``window_s``: seconds of quiet stepping per window (its
    step count from the quiet rates)."""
    import numba

    from daedalus.bench.lattices import lattice, scale_world
    from world.engine import BatchEngine

    every, before = numba.config.NUMBA_NUM_THREADS, numba.get_num_threads()
    rules, rows = setup.rules, []
    cases = []
    for row in scale_rows:
        n, sc = row["robots"], scale_world(row["robots"], 10**7)

        def make(kind, n=n, sc=sc):
            def build():
                eng = BatchEngine(sc, [7], rules, kernel_step=kind)
                eng.pos[0] = lattice(n, sc.R, np.random.default_rng(7))
                return eng
            return build

        cases.append((f"lattice of {n}", n, 1,
                      {"fused": make("fused"), "auto": make("auto"), "forced": make("wide")},
                      max(MIN_STEPS, round(window_s * row["steps_per_s"]))))
    field = setup.sc.with_overrides(world_steps=10**7)
    seeds = list(range(1, setup.envs + 1))

    def batch(kind):
        return lambda: BatchEngine(field, seeds, rules, kernel_step=kind)

    cases.append((f"field, {setup.envs} environments", setup.n, setup.envs,
                  {"fused": batch("fused"), "auto": batch("auto"), "forced": batch("fused")},
                  max(MIN_STEPS, round(window_s * field_rate))))
    try:
        for what, n, envs, make, steps in cases:
            out = {"what": what, "robots": n, "envs": envs}
            report(f"beside load, {what} ({steps} steps per window):")
            out["quiet"] = _pair("quiet", make, steps, setup.repeats, every, report)
            with busy_core():
                out["busy"] = _pair("beside a busy core", make, steps, setup.repeats, every,
                                    report)
            rows.append(out)
    finally:
        numba.set_num_threads(before)
    return {"busy_core": sorted(os.sched_getaffinity(0))[-1], "threads": every,
            "window_s": window_s, "rows": rows}
