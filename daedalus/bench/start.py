"""``daedalus bench start``: how long from the command to the first tick, cold and warm.

Each round runs ``daedalus run --agents N --max-ticks T`` twice in a row for every count
N: first on an empty numba cache (a fresh ``NUMBA_CACHE_DIR`` and kernel cache: a fresh
clone, a new machine, an upgraded numba), then again on the cache the first run filled.
*Command to first tick* is measured from outside, from just before the process is
started to the wall-clock time at which the world began its first tick (the summary's
``first_tick_at``), so it includes the interpreter, the imports, the router, every agent
process's start and join, and the kernels' compile (cold) or load (warm). Rounds
alternate cold and warm, so a load change on the machine hits both.

Also recorded per run: the world's own "kernels ready in N s" line (the compile, done in
a child process while the agents join), whether it said it was compiling, and how many
agents logged "world silent" (none should: a compiling world keeps publishing its status).
"""

from __future__ import annotations

import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RUN_TIMEOUT = 600.0  # s: one run, start to summary (a cold compile is minutes at worst)
_READY = re.compile(r"kernels ready in (\d+(?:\.\d+)?) s")


def one_run(agents: int, ticks: int, cache: Path, run_dir: Path) -> dict:
    """``daedalus run --agents agents --max-ticks ticks`` with numba's cache in ``cache``;
    the measured times (s) and what the world and its agents said."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache / "numba"),
           "DAEDALUS_KERNEL_CACHE": str(cache / "kernels")}
    cmd = [sys.executable, "-m", "daedalus", "run", "--agents", str(agents), "--max-ticks",
           str(ticks), "--no-dashboard", "--json", "--run-dir", str(run_dir)]
    t0 = time.time()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=RUN_TIMEOUT)
    t_end = time.time()
    if proc.returncode != 0:
        raise RuntimeError(f"daedalus run --agents {agents} exited {proc.returncode}: "
                           f"{proc.stderr.strip()[-400:]}")
    summary = json.loads(proc.stdout)
    first = summary.get("first_tick_at")
    ready = _READY.search(proc.stderr)
    silent = sum(log.read_text(errors="replace").count("world silent")
                 for log in (run_dir / "agents").glob("*.log"))
    return {
        "command_to_first_tick_s": round(first - t0, 2) if first else None,
        "in_process_to_first_tick_s": summary.get("seconds_to_first_tick"),
        "command_s": round(t_end - t0, 2),
        "kernels_ready_s": float(ready.group(1)) if ready else None,
        "said_compiling": "compiling the numba kernels" in proc.stderr,
        "agents_world_silent": silent,
        "joins": summary.get("joins"), "rejoins": summary.get("rejoins"),
        "coasted": summary.get("coasted"), "ticks": summary.get("world_ticks"),
    }


def bench_start(counts: list[int], ticks: int = 20, repeats: int = 2, report=print) -> dict:
    """Cold and warm start of ``daedalus run`` for each agent count, ``repeats`` rounds;
    the JSON object of ``daedalus bench start --json`` (medians over the rounds)."""
    rows = []
    for n in counts:
        runs: dict[str, list[dict]] = {"cold": [], "warm": []}
        for r in range(repeats):
            with tempfile.TemporaryDirectory(prefix="daedalus-start-") as tmp:
                tmp = Path(tmp)
                for kind in ("cold", "warm"):
                    res = one_run(n, ticks, tmp / "cache", tmp / f"run-{kind}")
                    runs[kind].append(res)
                    ready = (f"kernels compiled in {res['kernels_ready_s']:.0f} s"
                             if res["kernels_ready_s"] is not None
                             else "kernels from the cache")
                    report(f"{n} agents, round {r + 1}, {kind}: first tick "
                           f"{res['command_to_first_tick_s']} s after the command ({ready}; "
                           f"agents that logged 'world silent': {res['agents_world_silent']})")
        rows.append({"agents": n, "ticks": ticks, "runs": runs,
                     **{f"{k}_first_tick_s": _median(runs[k], "command_to_first_tick_s")
                        for k in runs},
                     "cold_kernels_ready_s": _median(runs["cold"], "kernels_ready_s"),
                     "world_silent": sum(x["agents_world_silent"]
                                         for k in runs for x in runs[k])})
    return {"counts": counts, "ticks": ticks, "repeats": repeats,
            "timing": "median over rounds; each round a cold run, then a warm one",
            "targets_s": {"cold": 20.0, "warm": 10.0}, "rows": rows}


def _median(runs: list[dict], key: str):
    values = [x[key] for x in runs if x.get(key) is not None]
    return round(statistics.median(values), 2) if values else None
