"""``daedalus experiment online``: Figs 6.3-7.5 and Table 7.1 (and the beyond-thesis switches).

On the batch engine by default; ``--distributed`` runs the same curves through a real
world process and one agent process per robot (one run at a time: slow, for checking).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from daedalus.cli.artifact_opt import add_artifact_option
from daedalus.cli.common import DefaultsHelp, add_robots_option, positive_int
from daedalus.cli.errors import UserError
from observer.experiments.sweeps import BY_NAME as SWEEP_NAMES

_Help = DefaultsHelp


CHOICES = ["6.3", "6.4", "7.2", "7.3", "7.4", "7.5", "table-7.1", "beyond", "all"]


def add_parser(kinds) -> None:
    on = kinds.add_parser("online", help="Chapters 6-7: DAEDALUS in the corridor",
                          formatter_class=_Help)
    on.add_argument("--figure", choices=CHOICES, default="all", help="which figure or table")
    on.add_argument("--runs", type=positive_int,
                    help="runs per curve (default 100; 2 with --quick)")
    on.add_argument("--quick", action="store_true",
                    help="small version for tests: 2 runs, 20 robots, 300 steps per stage; "
                         "--runs, --robots and --steps override each")
    on.add_argument("--steps", type=positive_int, help="steps allowed per stage (default 2000)")
    add_robots_option(on, "60")
    on.add_argument("--seed", type=int, default=1, help="seed of the environments")
    on.add_argument("--workers", type=positive_int, help="local processes (default: all cores)")
    on.add_argument("--dask", metavar="ADDRESS", help="run on a Dask cluster")
    on.add_argument("--distributed", action="store_true",
                    help="run through real agent processes over Zenoh (one run at a time: "
                         "not with --workers or --dask)")
    on.add_argument("--out", type=Path,
                    help="output directory (default runs/experiment-online-TIME)")
    on.add_argument("--json", action="store_true", help="print the results as JSON")
    on.add_argument("--learner-set", action="append", default=[], metavar="KEY=VALUE",
                    help="a learner setting on every learning curve (repeatable), e.g. "
                         "patience=10, mutation=range, left_behind_cost=0 (docs/learning.md)")
    on.add_argument("--scenario-set", action="append", default=[], metavar="KEY=VALUE",
                    help="a corridor knob on every curve (repeatable), e.g. goal_model=particle "
                         "(`daedalus scenarios` lists them)")
    on.add_argument("--rules", default=None,
                    help="parameter set instead of the small-obstacle rules the curves start "
                         "from (lj-occluded in Chapter 7, lj-evolved in Chapter 6; a control "
                         "with a set of its own keeps it), e.g. lj-evolved-particle")
    on.add_argument("--only-paired", action="store_true",
                    help="run only the curves of the figure's paired comparisons (sweeps)")
    on.add_argument("--sweep", choices=sorted(SWEEP_NAMES), default=None,
                    help="run once per value of this silent learner parameter "
                         "(observer/experiments/sweeps.py), each its own folder and "
                         "artifact: {value} in --out and --artifact is the value")
    on.add_argument("--learner-plugin", metavar="NAME", default="",
                    help="a learner of your own on every learning curve instead of DAEDALUS "
                         "(a registered name, an entry point or package.module:attr; "
                         "docs/api.md); the curves keep their labels, each row names its "
                         "learner")
    on.add_argument("--learner-settings", metavar="JSON", default=None,
                    help="the settings of --learner-plugin, a JSON object")
    add_artifact_option(on)
    on.set_defaults(func=main)


def learner_settings(pairs: list[str], option: str = "--learner-set",
                     example: str = "patience=10") -> dict:
    """``["patience=10", "mutation=range"]`` -> ``{"patience": 10, "mutation": "range"}``;
    values read as int, float, true/false, else text (LearnerConfig checks them)."""
    out = {}
    for text in pairs:
        key, sep, raw = text.partition("=")
        if not sep or not key.strip() or not raw.strip():
            raise UserError(f"{option} {text!r}: expected KEY=VALUE, e.g. {example}")
        raw = raw.strip()
        value: object = raw
        if raw.lower() in ("true", "false"):
            value = raw.lower() == "true"
        else:
            for kind in (int, float):
                try:
                    value = kind(raw)
                    break
                except ValueError:
                    pass
        out[key.strip()] = value
    return out


def _plugin_settings(args) -> dict:
    if args.learner_settings is None:
        return {}
    if not args.learner_plugin:
        raise UserError("--learner-settings needs --learner-plugin")
    try:
        settings = json.loads(args.learner_settings)
    except ValueError as exc:
        raise UserError(f"--learner-settings: not JSON ({exc})") from None
    if not isinstance(settings, dict):
        raise UserError("--learner-settings: a JSON object of settings")
    return settings


def main(args) -> int:
    if args.sweep:
        from daedalus.cli.experiment_sweep import run_sweep

        return run_sweep(args, main)
    return _run(args)


def _run(args) -> int:
    from daedalus.cli.study_run import StudyRun
    from observer.experiments.online import FIGURES

    if args.distributed and (args.workers or args.dask):
        raise UserError("--distributed runs one run at a time: drop --workers and --dask")
    figures = list(FIGURES) if args.figure == "all" else [args.figure]
    runs = args.runs or (2 if args.quick else 100)
    steps = args.steps or (300 if args.quick else None)
    robots = args.robots or (20 if args.quick else None)
    plan = _Plan(args, runs, steps, robots)
    n_curves = {fig: _check_figure(plan, fig) for fig in figures}
    results: dict[str, list[dict]] = {}
    md = ["# Chapters 6-7: DAEDALUS online learning", ""]
    files = []
    # --distributed: one run after another through processes, no pool
    with StudyRun(args, "online", pool=not args.distributed,
                  workers=1 if runs == 1 else None) as run:
        for fig in figures:
            t1 = time.monotonic()
            run.say(f"figure {fig}: {n_curves[fig]} curve(s) x {runs} runs ...")
            results[fig] = rows = _figure_rows(plan, fig, results, run.evaluator)
            part, pics = _report_figure(plan, fig, rows, run.out)
            md += [*part, f"({time.monotonic() - t1:.0f} s)\n"]
            files += pics
            run.say(f"figure {fig}: done in {time.monotonic() - t1:.0f} s")
    md.append(f"Wall time: {run.wall:.0f} s with {run.workers} worker(s), "
              f"{'distributed' if args.distributed else 'batch engine'}, seed {args.seed}.\n")
    from observer.experiments.online_report import write_outputs

    files = [*write_outputs(run.out, results, md), *files]
    keep = ("label", "learner", "rules", "rules_provenance", "runs", "survivors",
            "survivors_std", "surviving_pct", "colliding_pct", "losses", "paired",
            "paired_all", "paired_difference", "paired_se", "rules_events")
    curves = {fig: [{k: r[k] for k in keep if k in r} for r in rows]
              for fig, rows in results.items()}
    result = {"out": str(run.out), "figures": list(results), "seconds": round(run.wall, 1),
              "files": [str(f) for f in files], "curves": curves}
    return run.finish(
        result, lambda: f"{len(results)} figure(s) in {run.wall:.0f} s; tables in "
                        f"{run.out / 'online.md'}",
        runs=plan.runs, seed=args.seed, learner_set=plan.options, scenario_set=plan.overrides,
        rules=args.rules, only_paired=bool(args.only_paired),
        distributed=bool(args.distributed), results=results,
        **({"sweep": args.sweep_value} if getattr(args, "sweep_value", None) else {}))


class _Plan:
    """What the command line asks for, resolved once: the settings every figure uses."""

    def __init__(self, args, runs, steps, robots):
        self.args, self.runs, self.steps, self.robots = args, runs, steps, robots
        self.options = learner_settings(args.learner_set)
        self.overrides = learner_settings(args.scenario_set, "--scenario-set",
                                          "goal_model=particle")
        self.plugin_settings = _plugin_settings(args)

    def curves(self, fig):
        from observer.experiments.online import figure_curves

        a = self.args
        return figure_curves(fig, self.options, a.only_paired, self.overrides, a.rules,
                             a.learner_plugin, self.plugin_settings)


def _check_figure(plan: _Plan, fig: str) -> int:
    """The figure's curves, checked now in one line (not inside a worker); how many."""
    from observer.experiments.online import curve_setup

    try:
        curves = plan.curves(fig)
    except (TypeError, ValueError) as exc:  # LearnerError is a ValueError
        which = "--learner-plugin" if plan.args.learner_plugin else "--learner-set"
        raise UserError(f"{which}: {exc}") from None
    for c in curves:
        try:
            curve_setup(c, plan.steps, plan.robots)  # the scenario knobs and the rules
        except Exception as exc:  # ScenarioError, RulesError: one line, before any run
            raise UserError(f"{c.label}: {exc}") from None
    return len(curves)


def _figure_rows(plan: _Plan, fig: str, results: dict, evaluator) -> list[dict]:
    """One figure's rows: on the batch engine's pool, or through real agent processes."""
    from observer.experiments.online import run_figure

    a = plan.args
    if fig == "table-7.1" and "7.5" in results:
        return results["7.5"]  # the same curve on the same seeds
    if a.distributed:
        from daedalus.online_distributed import run_figure_distributed

        return run_figure_distributed(fig, plan.runs, a.seed, plan.steps, plan.robots,
                                      plan.curves(fig))
    return run_figure(fig, plan.runs, a.seed, evaluator, plan.steps, plan.robots,
                      progress=lambda line: print(line, file=sys.stderr, flush=True),
                      learner_options=plan.options, only_paired=a.only_paired,
                      overrides=plan.overrides, rules=a.rules, plugin=a.learner_plugin,
                      plugin_settings=plan.plugin_settings)


def _report_figure(plan: _Plan, fig: str, rows, out: Path) -> tuple[list[str], list]:
    """The figure's part of online.md and its pictures (and its tables on stdout)."""
    from observer.experiments import losses_report
    from observer.experiments import online_report as rep
    from observer.experiments.online import curve_setup, figure_curves

    sc = curve_setup(figure_curves(fig)[0], plan.steps, plan.robots)[0]
    md, files = rep.figure_report(fig, rows, out, (sc.world_width, sc.world_height))
    if not plan.args.json:
        print(rep.headline_text(fig, rows), flush=True)
        table = losses_report.loss_text(fig, rows)
        if table:
            print(table, flush=True)
    return md, [f for f in files if f is not None]
