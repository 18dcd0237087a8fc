"""docs/results.md's table of the evolved laws' shapes, from ``daedalus shapes``'s artifact."""

from __future__ import annotations


def _f(x, fmt: str = ".1f") -> str:
    return "-" if x is None else f"{x:{fmt}}"


def shapes_markdown(raw: dict) -> list[str]:
    """One row per shipped evolved set: the shapes of ``observer.law_shapes`` beside the
    thesis' (seed lines 712, 777-779, 787), the goal disc's capacity, the spacing probe."""
    rows = raw.get("sets") or []
    if not rows:
        return ["The artifact has no parameter sets."]
    out = ["Distances in world units (R = 50); the thesis' value in brackets. *Fmax_r "
           "below*: the robot-robot force is clamped at Fmax_r closer than this; *Fmax_o "
           "below*: the obstacle force is clamped at Fmax_o closer than this to the "
           "obstacle's centre (of its sensing range Ro + 20); *capacity*: the robots a "
           "hexagonal lattice at the law's equilibrium spacing (at R) fits inside the 4 R "
           "goal disc; *empty field*: robots of 100 within 4 R at the end of Chapter 5's "
           "field without obstacles (5 runs); *at R*: eq 4.2's penalty with the "
           "equilibrium moved to R (2 d_r = c_r) minus the evolved set's, on the set's own "
           "training world and environments (paired, mean ± standard error).", "",
           "| set | trained on | equilibrium | Fmax_r below | Fmax_o below | G_r / G_t | "
           "on a bound | capacity (at R) | empty field | at R - evolved |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        th = r.get("thesis") or {}
        world = (f"{r.get('scenario')}, {'occlusion' if r.get('occlusion') else 'no occlusion'}"
                 f", Ro {r['obstacle_radius']:g}")
        fo = ("whole range" if r.get("fmax_o_whole_range")
              else _f(r.get("fmax_o_below"))) + f" of {r['sense_range']:g}"
        if th.get("fmax_o_below") is not None:
            fo += f" [{th['fmax_o_below']:g}]"
        probe = r.get("spacing_probe") or {}
        d = probe.get("at_r_minus_evolved")
        at_r = "-" if not d else (f"{d['difference']:+.1f} ± {d['se']:.1f} "
                                  f"({d['worse_envs']}/{d['better_envs']} worse/better)")
        ef = r.get("empty_field") or {}
        out.append(
            f"| `{r['set']}` | {world} | {r['equilibrium']:.1f} [{th.get('equilibrium', 50):g}] | "
            f"{_f(r.get('fmax_r_below'))} [{_f(th.get('fmax_r_below'), 'g')}] | {fo} | "
            f"{_f(r.get('g_over_g_t'), '.2f')} | {', '.join(r.get('on_bounds') or []) or '-'} | "
            f"{r['capacity_at_equilibrium']} ({r['capacity_at_r']}) | "
            f"{_f(ef.get('reached_mean'))} | {at_r} |")
    return out
