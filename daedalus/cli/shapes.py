"""``daedalus shapes``: every shipped evolved law beside the shapes the thesis gives it.

For each evolved parameter set of agents/params/ (its provenance says ``evolved``):
the robot-robot equilibrium and ``Fmax_r`` onset, where ``Fmax_o`` stops, the Newtonian
``G_r / G_t``, the alleles on a bound, the goal disc's capacity at the law's spacing and
in an empty field, and, for LJ sets, eq 4.2's terms with the equilibrium moved to R
(``observer/law_shapes.py``). ``--artifact`` writes them; docs/results.md's table is
generated from that file by ``daedalus tables``.
"""

from __future__ import annotations

import json
import sys

from daedalus.cli.artifact_opt import add_artifact_option, write_artifact
from daedalus.cli.common import print_json

THESIS = {  # seed lines 712, 777-779, 786-787
    "newtonian": {"equilibrium": 50.0, "fmax_r_below": 35.0, "fmax_o_below": None},
    "lj": {"equilibrium": 50.0, "fmax_r_below": 45.0, "fmax_o_below": 14.0},
}


def add_parser(sub) -> None:
    p = sub.add_parser("shapes", help="the shipped evolved laws beside the shapes the thesis "
                                      "gives them (equilibrium, Fmax onsets, capacity)")
    p.add_argument("--envs", type=int, default=10,
                   help="training environments of the spacing probe (LJ sets)")
    p.add_argument("--no-probe", action="store_true", help="skip the spacing probe")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_artifact_option(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from importlib import resources
    from pathlib import Path

    from agents import params
    from observer.experiments.online import rules_provenance
    from observer.law_shapes import shapes, spacing_probe

    rows = []
    for path in sorted(Path(str(resources.files("agents") / "params")).glob("*.json")):
        doc = json.loads(path.read_text(encoding="utf-8"))
        prov = doc.get("provenance") or {}
        if prov.get("kind") != "evolved":
            continue
        law = doc["law"]
        g = params.load(law, path.stem)
        world = rules_provenance(law, path.stem)  # the training world, older files too
        radius = float(world.get("obstacle_radius") or 10.0)
        print(f"{path.stem}: shapes ...", file=sys.stderr, flush=True)
        row = {"set": path.stem, "law": law, "scenario": prov.get("scenario"),
               "goal_model": (prov.get("overrides") or {}).get("goal_model"),
               "occlusion": world.get("occlusion"), **shapes(law, g, radius),
               "thesis": THESIS[law]}
        if law == "lj" and not args.no_probe:
            print(f"{path.stem}: spacing probe on {prov.get('scenario')} ...", file=sys.stderr,
                  flush=True)
            row["spacing_probe"] = spacing_probe(law, g, prov, args.envs)
        rows.append(row)
    out = {"sets": rows, "thesis": THESIS, "envs": args.envs}
    write_artifact(args, "law-shapes", out)
    if args.json:
        print_json(out)
    else:
        for r in rows:
            print(f"{r['set']}: equilibrium {r['equilibrium']:.1f}, Fmax_r below "
                  f"{r['fmax_r_below']}, Fmax_o below {r['fmax_o_below']} (of "
                  f"{r['sense_range']:g}), capacity {r['capacity_at_equilibrium']} "
                  f"(at R {r['capacity_at_r']}), empty field "
                  f"{r['empty_field']['reached_mean']:.1f}/{r['empty_field']['robots']}")
    return 0
