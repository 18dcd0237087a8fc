"""docs/results.md's table of the offline evolutions, from their artifacts.

One row per ``docs/artifacts/evolve-*.json`` (written by ``daedalus evolve --artifact``):
the training world, the budget, the best penalty, the wall time, the generations'
seconds beside the genomes run (each on every environment of the run), the best set's
share at the (last) goal on held-out environments at the end of the run, and whether
the shipped set is that run's best genome.
"""

from __future__ import annotations

import json
from pathlib import Path

from daedalus import artifacts
from world import scenario

SHIPPED = {"evolve-lj": "lj-evolved", "evolve-newtonian": "newtonian-evolved",
           "evolve-lj-occluded": "lj-occluded", "evolve-lj-large": "lj-large",
           "evolve-lj-large-clear": "lj-large-clear"}


def _shipped_same(params_dir: Path, name: str, best: list) -> str:
    try:
        values = json.loads((params_dir / f"{name}.json").read_text(encoding="utf-8"))["params"]
    except (OSError, ValueError, KeyError):
        return "not shipped"
    values = list(values.values()) if isinstance(values, dict) else values
    return "yes" if [float(v) for v in values] == [float(v) for v in best] else "no"


def _world_of(prov: dict) -> dict:
    """The training world's facts from its scenario (older files name only that)."""
    try:
        over = {k: v for k, v in (prov.get("overrides") or {}).items()
                if k != "controller_law"}
        sc = scenario.load(prov.get("scenario") or "field", **over)
    except Exception:  # noqa: BLE001  (a scenario this installation does not ship)
        return {}
    return {"robots": sc.robots_count, "obstacle_radius": sc.obstacles_radius,
            "occlusion": bool(sc.obstacles_occlusion)}


def evolve_rows(directory: Path, params_dir: Path) -> list[str]:
    out = ["| set | world | population x generations x environments | best penalty | "
           "wall time (workers) | generations' seconds / genomes run | best set at the goal "
           "(held-out) | "
           "shipped is the best | commit |",
           "|---|---|---|---|---|---|---|---|---|"]
    for stem, name in SHIPPED.items():
        path = directory / f"{stem}.json"
        if not path.exists():
            out.append(f"| `{name}` | not measured yet | | | | | | | |")
            continue
        doc = artifacts.read(path)
        raw, prov = doc["raw"], doc["provenance"]
        try:
            best = json.loads(Path(raw["best"]).read_text(encoding="utf-8"))["provenance"]
        except (OSError, ValueError, KeyError):
            best = {}
        world = best.get("world") or _world_of(best)
        cfg = best.get("config") or {}
        where = (f"{best.get('scenario', '?')} ({world.get('robots', '?')} robots, Ro "
                 f"{world.get('obstacle_radius', '?')}, "
                 f"{'occlusion' if world.get('occlusion') else 'no occlusion'})")
        budget = (f"{cfg.get('population', '?')} x {raw.get('generations', '?')} x "
                  f"{cfg.get('envs', '?')}")
        probe = raw.get("best_reached_per_generation") or {}
        last = max(probe, key=int) if probe else None
        reached = f"{100 * probe[last]:.1f}% (generation {last})" if last else "not recorded"
        secs, runs = raw.get("generation_seconds_total"), raw.get("evaluated_total")
        cost = (f"{secs:.1f} s / {runs}" if isinstance(secs, (int, float)) and runs
                else "not recorded")
        commit = (prov.get("commit") or "?")[:7] + (" (dirty)" if prov.get("dirty") else "")
        out.append(f"| `{name}` | {where} | {budget} | {raw['best_penalty']:.4f} | "
                   f"{prov.get('seconds', 0):.1f} s ({raw.get('workers')}) | {cost} | "
                   f"{reached} | {_shipped_same(params_dir, name, raw['best_params'])} | "
                   f"{commit} |")
    return out
