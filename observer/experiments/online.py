"""The Chapter 6-7 studies: DAEDALUS in the corridor, on the batch engine (or distributed).

A *curve* is one configuration (scenario overrides, parameter set, learner, mutation
rates) run on ``runs`` environments; a *figure* is a list of curves on the same seeds.
Every curve reports, per goal, the mean number of robots that reached it, the share
of those that had collided on the way, and (for Table 7.1) the survivors by mutation
rate, both the rate they carry on arrival and the group they started in.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from functools import partial

import numba
import numpy as np

from agents import params
from agents.learner import COUNTS, HETEROGENEOUS_RATES
from agents.learner_kinds import learner_of
from agents.learner_registry import learner_config
from observer.experiments import layer
from observer.experiments.losses import KEEP_POSITIONS, LossTracker
from observer.experiments.losses import summary as loss_summary
from observer.metrics import Accumulator
from observer.stepping import Metrics, Reporter, run_to_end
from world import scenario
from world.online import OnlineEngine, OnlineSetup

# The parameter sets the curves start from (agents/params/; docs/results.md says which
# curve uses which, each file's provenance says how it was evolved):
CH6_RULES = "lj-evolved"  # the offline field, small obstacles, no obstructed perception
CH7_RULES = "lj-occluded"  # the same field with obstructed perception (Ch. 7 captions)
LARGE_RULES = "lj-large"  # large obstacles, obstructed perception (Fig 7.2 large/large)
LARGE_CLEAR_RULES = "lj-large-clear"  # large obstacles, none (Fig 6.4's offline control)


@dataclass(frozen=True)
class Curve:
    label: str
    learner: str = "none"  # none | obstacle | mutate | receive
    scheme: float | str = 0.05
    extended: bool = False
    switches: tuple[str, ...] = ()  # warn, credit, gas
    # the parameter set; curves that start from the small-obstacle rules have
    # ``small_rules`` (``--rules`` replaces their set, never a control's own)
    rules: str = CH7_RULES
    small_rules: bool = True
    overrides: dict = field(default_factory=dict)
    # LearnerConfig fields beyond the curve's kind (patience, mutation, allele_sigma,
    # mutate_received, left_behind_cost, ...); empty: today's defaults
    learner_options: dict = field(default_factory=dict)
    # a learner of the user's (agents.learner_registry) in place of DAEDALUS on this
    # learning curve, with its settings; "": DAEDALUS
    plugin: str = ""
    plugin_settings: dict = field(default_factory=dict)

    def learner_config(self):
        """What ``MindConfig.learner`` holds for this curve (None: fixed rules)."""
        if self.learner == "none":
            return None
        if self.plugin:
            return learner_config(self.plugin, self.plugin_settings)
        return learner_of(self.learner, self.switches,
                          **{"extended": self.extended, **self.learner_options})


NO_OCCLUSION = {"obstacles_occlusion": False}  # Ch. 6 has no obstructed perception
SMALL = {"obstacles_radius": 10.0}

FIGURES: dict[str, list[Curve]] = {
    "6.3": [Curve("DAEDALUS (collisions)", "obstacle", 0.01, rules=CH6_RULES,
                  overrides=NO_OCCLUSION)],
    # "we ran our offline approach on this more difficult task" (thesis §6.5.2)
    "6.4": [Curve("offline rules", rules=LARGE_CLEAR_RULES, small_rules=False,
                  overrides=NO_OCCLUSION),
            Curve("DAEDALUS (collisions)", "obstacle", 0.01, rules=CH6_RULES,
                  overrides=NO_OCCLUSION),
            Curve("DAEDALUS (survival)", "mutate", 0.01, rules=CH6_RULES,
                  overrides=NO_OCCLUSION),
            # the DAEDALUS curves' own rules without learning: what learning adds
            Curve("lj-evolved, no learning", rules=CH6_RULES, overrides=NO_OCCLUSION)],
    "7.2": [Curve("small/small", overrides=SMALL),
            Curve("large/large", rules=LARGE_RULES, small_rules=False),
            Curve("NO DAEDALUS small/large"),
            Curve("DAEDALUS small/large 5%", "receive", 0.05)],
    "7.3": [Curve(f"homogeneous {r}%", "receive", r / 100) for r in (1, 3, 5, 7, 9)],
    "7.4": [Curve("heterogeneous", "receive", "heterogeneous")],
    "7.5": [Curve("extended heterogeneous", "receive", "heterogeneous", extended=True)],
    "table-7.1": [Curve("extended heterogeneous", "receive", "heterogeneous", extended=True)],
    "beyond": [Curve("extended heterogeneous", "receive", "heterogeneous", extended=True),
               Curve("+ warn", "receive", "heterogeneous", True, ("warn",)),
               Curve("+ credit", "receive", "heterogeneous", True, ("credit",)),
               Curve("+ gas", "receive", "heterogeneous", True, ("gas",)),
               Curve("+ warn + credit + gas", "receive", "heterogeneous", True,
                     ("warn", "credit", "gas"))],
}


def curve_setup(curve: Curve, steps: int | None, robots: int | None):
    """``(scenario, OnlineSetup)`` of a curve: the corridor with its overrides, the base
    rules, the learner, the mutation rates; the initial 1% mutation only when learning."""
    over = dict(curve.overrides)
    if steps:
        over["world_steps"] = steps
    if robots:
        over["robots_count"] = robots
    sc = scenario.load("corridor", **over)
    base = params.load(sc.controller_law, curve.rules)
    init = 0.01 if curve.learner != "none" else 0.0
    return sc, OnlineSetup(base, curve.learner_config(), curve.scheme, init)


class _RatesOnArrival(Reporter):
    """At each stage's close, the robots that arrived counted by the mutation rate they
    carry (``by_rate``) and by the group they started in (``by_group``), both
    ``(B, stages + 1, rates)``."""

    def __init__(self, oe, start, rates, by_rate, by_group) -> None:
        self.oe, self.start, self.rates = oe, start, rates
        self.by_rate, self.by_group = by_rate, by_group

    def after(self, res, live) -> None:
        for env, stage, _surv, _dmg in res.closed:
            arrived = self.oe.eng.active[env]
            mu = self.oe.mutation_rates()[env]
            for j, r in enumerate(self.rates):
                self.by_rate[env, stage + 1, j] = int((arrived & np.isclose(mu, r)).sum())
                self.by_group[env, stage + 1, j] = int(
                    (arrived & np.isclose(self.start[env], r)).sum())


def run_curve(task: tuple) -> dict:
    """``task = (curve, seeds, steps, robots)``: the curve on those environments (picklable)."""
    curve, seeds, steps, robots = task
    numba.set_num_threads(1)
    t0 = time.monotonic()
    sc, setup = curve_setup(curve, steps, robots)
    oe = OnlineEngine(sc, seeds, setup)
    acc = Accumulator(oe.B, oe.N)
    stages = sc.world_stages
    rates = list(HETEROGENEOUS_RATES)
    by_rate = np.zeros((oe.B, stages + 1, len(rates)), np.int64)  # rate carried on arrival
    by_group = np.zeros_like(by_rate)  # the group a robot started in
    start = oe.initial_rates()
    for j, r in enumerate(rates):
        by_rate[:, 0, j] = by_group[:, 0, j] = np.isclose(start, r).sum(axis=1)
    losses = LossTracker(oe.eng, stages)
    run_to_end(oe, losses, Metrics(acc), _RatesOnArrival(oe, start, rates, by_rate, by_group))
    runs = acc.results()
    surv = np.zeros((len(runs), stages))
    dmg = np.zeros((len(runs), stages))
    for k, r in enumerate(runs):
        surv[k, :len(r.survivors)] = r.survivors[:stages]
        dmg[k, :len(r.damaged_survivors)] = r.damaged_survivors[:stages]
    return {"label": curve.label, "learner": _learner_name(curve), "survivors": surv,
            "events": rules_events(oe),
            "rules": curve.rules, "rules_provenance": rules_provenance(sc.controller_law,
                                                                       curve.rules),
            "damaged": dmg, "by_rate": by_rate,
            "by_group": by_group, "exchanges": oe.exchanges, "robots": oe.N,
            "losses": losses.counts, "losses_alone": losses.alone,
            "loss_points": losses.points,
            "seconds": time.monotonic() - t0, "ticks": oe.eng.tick}


def rules_events(oe: OnlineEngine) -> dict:
    """The learner's counts per run ``{count: (B,)}`` (agents.learner.COUNTS: mutations
    drawn per block and replies, each with ``*_changed``); empty without DAEDALUS."""
    learner = getattr(oe.state, "learner", None)
    L = dict(learner.items()) if learner is not None else {}
    keys = [f"{k}{c}" for k in COUNTS for c in ("", "_changed")]
    if not all(k in L for k in keys):
        return {}
    return {k: np.asarray(L[k]).reshape(oe.B, oe.N).sum(axis=1) for k in keys}


def events_summary(events: dict) -> dict:
    """Per count: the mean per run, and for each tried count the share that changed the
    rules (None when nothing was tried)."""
    out = {}
    for k in COUNTS:
        if k not in events:
            continue
        tried, changed = float(events[k].sum()), float(events[k + "_changed"].sum())
        runs = max(1, events[k].size)
        out[k] = {"per_run": tried / runs, "changed_per_run": changed / runs,
                  "changed_share": changed / tried if tried else None}
    return out


def rules_provenance(law: str, name: str) -> dict:
    """Where a curve's parameter set comes from: ``{file, kind, scenario, occlusion,
    obstacle_radius, vmax, population, generations, envs, seed, commit, dirty}`` (None where the
    file does not say; ``occlusion`` from the file's world, else from its scenario)."""
    path = params.resolve(law, name)
    prov = params.read(path).get("provenance") or {}
    cfg = prov.get("config") or {}
    world = dict(prov.get("world") or {})
    if not world and prov.get("scenario"):
        try:  # older files name the scenario and its overrides only
            sc = scenario.load(prov["scenario"], **(prov.get("overrides") or {}))
            world = {"occlusion": bool(sc.obstacles_occlusion),
                     "obstacle_radius": sc.obstacles_radius, "vmax": sc.robots_vmax}
        except Exception:  # a scenario this installation does not ship
            world = {}
    return {"file": path.name, "kind": prov.get("kind"), "scenario": prov.get("scenario"),
            "occlusion": world.get("occlusion"), "obstacle_radius": world.get("obstacle_radius"),
            "vmax": world.get("vmax"), "population": cfg.get("population"),
            "generations": cfg.get("generations"), "envs": cfg.get("envs"),
            "seed": prov.get("seed"), "commit": prov.get("commit"),
            "dirty": prov.get("dirty")}


def _learner_name(curve: Curve) -> str:
    return "none" if curve.learner == "none" else (curve.plugin or "daedalus")


def merge(parts: list[dict]) -> dict:
    """Join the chunks of one curve (runs are independent)."""
    out = dict(parts[0])
    for k in ("survivors", "damaged", "by_rate", "by_group", "losses", "losses_alone"):
        if k in out:
            out[k] = np.concatenate([p[k] for p in parts])
    if "loss_points" in out:  # run indices of each chunk follow the chunks before it
        points, first = [], 0
        for p in parts:
            points += [(run + first, *rest) for run, *rest in p["loss_points"]]
            first += p["survivors"].shape[0]
        out["loss_points"] = [pt for pt in points if pt[0] < KEEP_POSITIONS]
    if all(p.get("events") for p in parts):
        out["events"] = {k: np.concatenate([p["events"][k] for p in parts])
                         for k in parts[0]["events"]}
    out["exchanges"] = sum(p["exchanges"] for p in parts)
    out["seconds"] = sum(p["seconds"] for p in parts)
    return out


def summarise(res: dict) -> dict:
    """Means per goal: survivors, % surviving, % of survivors that had collided."""
    s, d = res["survivors"], res["damaged"]
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(s > 0, 100.0 * d / np.where(s > 0, s, 1), np.nan)
    out = {
        "label": res["label"], "learner": res.get("learner", "daedalus"),
        "rules": res.get("rules"), "rules_provenance": res.get("rules_provenance"),
        "runs": int(s.shape[0]), "robots": res["robots"],
        "survivors": s.mean(axis=0).tolist(), "survivors_std": s.std(axis=0).tolist(),
        "surviving_pct": (100.0 * s.mean(axis=0) / res["robots"]).tolist(),
        "colliding_pct": [float(np.nanmean(ratio[:, g])) if np.isfinite(ratio[:, g]).any()
                          else None for g in range(s.shape[1])],
        "survivors_runs": s.tolist(),  # (runs, goals), in seed order: for paired analysis
        "by_rate": res["by_rate"].mean(axis=0).tolist(),
        "by_group": res["by_group"].mean(axis=0).tolist(),
        "exchanges_per_run": res["exchanges"] / max(1, s.shape[0]),
        "rules_events": events_summary(res.get("events") or {}),
        "seconds": round(res["seconds"], 1),
    }
    if "losses" in res:  # the batch engine's runs (the distributed driver has none)
        out["losses"] = loss_summary(res["losses"], res.get("losses_alone"))
        out["loss_points"] = [list(p) for p in res["loss_points"]]
    return out


# Paired comparisons reported per figure: (curve, baseline), both run on the same seeds.
PAIRS: dict[str, list[tuple[str, str]]] = {
    "6.4": [("DAEDALUS (collisions)", "offline rules"), ("DAEDALUS (survival)", "offline rules"),
            ("DAEDALUS (collisions)", "lj-evolved, no learning"),
            ("DAEDALUS (survival)", "lj-evolved, no learning")],
    "7.2": [("DAEDALUS small/large 5%", "NO DAEDALUS small/large")],
    "beyond": [(c.label, "extended heterogeneous") for c in FIGURES["beyond"][1:]],
}


def add_paired(figure: str, rows: list[dict]) -> list[dict]:
    """Attach to each compared curve its paired difference from its baseline
    (:func:`observer.experiments.layer.paired` on the survivors per goal, run by run on
    the same seeds): per goal the mean difference, its standard error and how many runs
    were better / worse; plus ``paired_difference`` and ``paired_se`` at the last goal.
    A curve compared with several baselines has each in ``paired_all`` (the list, in
    :data:`PAIRS` order) and the first in ``paired``. Rows are changed in place."""
    by_label = {r["label"]: r for r in rows}
    for label, base in PAIRS.get(figure, []):
        if label not in by_label or base not in by_label:
            continue
        a = np.asarray(by_label[label]["survivors_runs"], np.float64)
        b = np.asarray(by_label[base]["survivors_runs"], np.float64)
        if a.shape != b.shape or a.ndim != 2 or a.shape[0] == 0:
            continue
        p = layer.paired(a, b)
        p = {"baseline": base, "runs": a.shape[0], **p}
        row = by_label[label]
        row.setdefault("paired_all", []).append(p)
        if len(row["paired_all"]) == 1:
            row.update(paired=p, paired_difference=p["difference"][-1], paired_se=p["se"][-1])
    return rows


def figure_curves(figure: str, learner_options: dict | None = None,
                  only_paired: bool = False, overrides: dict | None = None,
                  rules: str | None = None, plugin: str = "",
                  plugin_settings: dict | None = None) -> list[Curve]:
    """The curves of ``figure``; ``learner_options`` (LearnerConfig fields) set on every
    learning curve; ``only_paired``: just the curves of the figure's paired comparisons
    (a sensitivity sweep needs no controls); ``overrides`` (scenario knobs, e.g.
    ``goal_model``) on every curve; ``rules`` replaces the default parameter set (curves
    with a set of their own keep it); ``plugin``: a learner of the user's on every
    learning curve instead of DAEDALUS (labels stay, so the figure's pairs still
    compare; each row's ``learner`` names it). Bad options raise ``ValueError``."""
    curves = FIGURES[figure]
    if overrides:
        curves = [replace(c, overrides={**c.overrides, **overrides}) for c in curves]
    if rules:
        curves = [replace(c, rules=rules) if c.small_rules else c for c in curves]
    if only_paired:
        keep = {label for pair in PAIRS.get(figure, []) for label in pair}
        curves = [c for c in curves if c.label in keep]
    if plugin:
        if learner_options:
            raise ValueError("learner options belong to DAEDALUS; a plugin takes its own "
                             "settings")
        curves = [replace(c, plugin=plugin, plugin_settings=dict(plugin_settings or {}))
                  if c.learner != "none" else c for c in curves]
        for c in curves:
            c.learner_config()  # resolve and validate now, in this process
    if learner_options:
        curves = [replace(c, learner_options={**c.learner_options, **learner_options})
                  if c.learner != "none" else c for c in curves]
        for c in curves:
            c.learner_config()  # validate now, in this process
    return curves


def curve_runs(curve: Curve, seeds: list[int], steps: int | None = None,
               robots: int | None = None) -> dict:
    """The experiment layer's ``run``: :func:`run_curve` on ``(curve, seeds, steps, robots)``."""
    return run_curve((curve, seeds, steps, robots))


def figure_experiment(figure: str, curves: list[Curve], runs: int, seed: int,
                      steps: int | None = None, robots: int | None = None,
                      run=curve_runs) -> layer.Experiment:
    """One figure as an experiment of the layer: its curves on the same ``runs`` seeds;
    ``run`` (``curve_runs``, or the distributed driver's) takes ``steps`` and ``robots``."""
    return layer.Experiment(f"fig-{figure}", partial(run, steps=steps, robots=robots),
                            curves, metrics=("survivors",), runs=runs, seed=seed)


def figure_rows(figure: str, result: layer.Result) -> list[dict]:
    """The figure's rows (:func:`summarise` of each curve's chunks), paired per ``PAIRS``."""
    return add_paired(figure, [summarise(merge(parts)) for parts in result.chunks.values()])


def run_figure(figure: str, runs: int, seed: int, evaluator, steps: int | None = None,
               robots: int | None = None, progress=None, learner_options: dict | None = None,
               only_paired: bool = False, overrides: dict | None = None,
               rules: str | None = None, plugin: str = "",
               plugin_settings: dict | None = None) -> list[dict]:
    """Every curve of one figure (see :func:`figure_curves`) on the same ``runs`` seeds,
    through the experiment layer on ``evaluator``; ``progress(line)`` per finished chunk."""
    curves = figure_curves(figure, learner_options, only_paired, overrides, rules, plugin,
                           plugin_settings)
    exp = figure_experiment(figure, curves, runs, seed, steps, robots)
    return figure_rows(figure, layer.run(exp, evaluator, progress))
