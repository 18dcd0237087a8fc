"""``daedalus evolve``: the offline EA with a global observer (thesis Ch. 4).

Writes a run directory (checkpoint after every generation, history, best parameter
file, pictures). ``--resume DIR`` continues a killed run to the same result as an
unbroken one; Ctrl-C stops after saving what is done and says how to resume.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from daedalus.cli.artifact_opt import add_artifact_option, write_artifact
from daedalus.cli.common import (
    DefaultsHelp,
    add_robots_option,
    non_negative_int,
    positive_int,
    print_json,
    scenario_overrides,
)
from daedalus.cli.errors import UserError


def _fraction(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {text!r}") from None
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {v}")
    return v


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {v}")
    return v


def add_parser(sub) -> None:
    p = sub.add_parser("evolve", help="offline EA: evolve force-law parameters (thesis Ch. 4)",
                       formatter_class=DefaultsHelp)
    p.add_argument("--law", choices=["lj", "newtonian"], default="lj", help="force law")
    p.add_argument("--population", type=positive_int, default=100, help="individuals")
    p.add_argument("--generations", type=positive_int, default=None,
                   help="populations evaluated, the initial one included (default 100)")
    p.add_argument("--envs", type=positive_int, default=5,
                   help="environment instances per individual (eq 4.2)")
    p.add_argument("--seed", type=int, default=1, help="EA seed (environments derive from it)")
    p.add_argument("--pm", type=_fraction, default=None, help="mutation probability per allele "
                   "(default 1/L)")
    p.add_argument("--sigma", type=_positive_float, default=0.1,
                   help="Gaussian step, as a fraction of each allele's range")
    p.add_argument("--crossover", type=_fraction, default=0.7, help="one-point crossover rate")
    p.add_argument("--elite", type=non_negative_int, default=1, help="best kept unchanged")
    p.add_argument("--bounds", help="JSON file {allele: [low, high]} narrowing the thesis bounds")
    p.add_argument("--scenario", default="field", help="training world (field, field-large, "
                   "corridor: the five-stage task scored whole, docs/physics.md)")
    p.add_argument("--scenario-set", action="append", default=[], metavar="KEY=VALUE",
                   help="a scenario knob for the training world, repeatable, e.g. "
                        "obstacles_occlusion=false")
    p.add_argument("--fitness", default="thesis",
                   help="the penalty to minimise: thesis (eq 4.2), a registered name, or "
                        "package.module:function (docs/api.md)")
    add_robots_option(p, "the scenario's, 40")
    p.add_argument("--obstacles", type=non_negative_int,
                   help="obstacles (default: the scenario's, 90 in the field)")
    p.add_argument("--steps", type=positive_int, help="permitted time (default: 2000 steps)")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="local worker processes (default: all cores; 1 = in this process)")
    p.add_argument("--dask", metavar="ADDRESS", help="evaluate on a Dask cluster "
                   "(tcp://scheduler:8786; needs the cluster extra)")
    p.add_argument("--out", type=Path, help="run directory (default runs/evolve-LAW-sSEED-TIME)")
    p.add_argument("--resume", type=Path, metavar="DIR", help="continue the run in DIR "
                   "(its own settings are used; --generations may extend it)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG pictures")
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    add_artifact_option(p)
    p.set_defaults(func=main)


def _build(args):
    from observer.ea import EAConfig
    from observer.evolution import Evolution, EvolutionError, read_bounds

    try:
        if args.resume:
            return Evolution.resume(args.resume, args.generations)
        cfg = EAConfig(population=args.population, generations=args.generations or 100,
                       envs=args.envs, pm=args.pm, sigma=args.sigma,
                       crossover=args.crossover, elite=args.elite)
        cfg.validate()
        bounds = read_bounds(args.law, args.bounds) if args.bounds else None
        out = args.out or Path("runs") / (f"evolve-{args.law}-s{args.seed}-"
                                          f"{time.strftime('%Y%m%d-%H%M%S')}")
        if (Path(out) / "checkpoint.json").exists():
            raise UserError(f"{out} already holds a run; use --resume {out} or another --out")
        from daedalus.cli.experiment_online import learner_settings

        over = learner_settings(args.scenario_set, "--scenario-set", "obstacles_occlusion=false")
        over.update(scenario_overrides(args, ("robots", "obstacles", "steps")))
        command = "daedalus evolve " + " ".join(shlex.quote(a) for a in sys.argv[2:])
        from daedalus.artifacts import tree

        return Evolution(out, args.law, cfg, args.seed, args.scenario, over, command=command,
                         bounds=bounds, fitness=args.fitness, origin=tree())
    except (EvolutionError, ValueError) as exc:
        raise UserError(str(exc)) from None


def main(args) -> int:
    from daedalus.cli.common import progress_bar
    from observer.evaluators import make_evaluator

    ev = _build(args)
    done0 = ev.state.generation if ev.state else 0
    evaluator = None
    if ev.finished:
        print(f"{ev.out}: already finished ({ev.state.generation} generations)", file=sys.stderr)
    else:
        try:
            evaluator = make_evaluator(args.workers, args.dask)
        except RuntimeError as exc:
            raise UserError(str(exc)) from None
        print(f"evolving {ev.law} in {ev.out} ({evaluator.name}, {evaluator.workers} workers); "
              f"resume with: daedalus evolve --resume {ev.out}", file=sys.stderr)
        tty = sys.stderr.isatty()
        try:
            with progress_bar(enabled=tty) as bar:
                task = bar.add_task(f"evolve {ev.law}", total=ev.cfg.generations,
                                    completed=done0, info="")

                def progress(h: dict) -> None:
                    info = (f"best {h['best']:.2f}  mean {h['mean']:.2f}  "
                            f"best so far {h['best_so_far']:.2f}")
                    bar.update(task, completed=h["generation"], info=info)
                    if not tty:  # logs and CI: one plain line per generation
                        print(f"generation {h['generation']}/{ev.cfg.generations}: {info} "
                              f"({h['seconds']:.1f} s)", file=sys.stderr, flush=True)

                ev.run(evaluator, progress)
        except KeyboardInterrupt:
            g = ev.state.generation if ev.state else 0
            print(f"interrupted after generation {g}; continue with: "
                  f"daedalus evolve --resume {ev.out}", file=sys.stderr)
            return 130
        finally:
            evaluator.close()
    pictures = []
    if not args.no_plots:
        from observer.plots import plot_fitness, plot_force_laws

        sc = ev.scenario
        pictures = [
            str(plot_fitness(ev.state.history, ev.out / "fitness.png",
                             f"{ev.law}: penalty per generation (seed {ev.seed})")),
            str(plot_force_laws(ev.law, ev.state.best, ev.out / "force-laws.png",
                                sc.R, sc.obstacles_radius, f"evolved {ev.law} force law")),
        ]
    result = {"out": str(ev.out), "law": ev.law, "generations": ev.state.generation,
              "best_penalty": ev.state.best_penalty, "best": str(ev.out / "best.json"),
              "pictures": pictures}
    hist = ev.state.history
    # one evaluation = one genome on one environment (a genome run is ``envs`` of them)
    per_eval = (sum(float(h["seconds"]) for h in hist)
                / max(1, sum(int(h.get("evaluated") or 0) for h in hist) * ev.cfg.envs))
    write_artifact(args, f"evolve-{ev.law}", {
        **result, "workers": evaluator and evaluator.workers,
        "evaluator": evaluator and evaluator.name,
        "generations_this_run": ev.state.generation - done0,
        "generation_seconds_total": round(sum(float(h["seconds"]) for h in hist), 3),
        "evaluated_total": sum(int(h.get("evaluated") or 0) for h in hist),
        "best_params": [float(x) for x in ev.state.best],
        "best_per_generation": [h["best"] for h in hist],
        "mean_per_generation": [h["mean"] for h in hist],
        # the share of the robots the best set brings to the (last) goal on held-out
        # environments, every few generations: did the run saturate?
        "best_reached_per_generation": {str(h["generation"]): h["best_reached"]
                                        for h in hist if "best_reached" in h},
        # one evaluation = one genome on one environment; wall time of the whole pool,
        # and that times the workers (what one core spends on one)
        "wall_seconds_per_evaluation": round(per_eval, 5),
        "core_seconds_per_evaluation": round(per_eval * (evaluator.workers if evaluator
                                                          else 1), 5)})
    if args.json:
        print_json(result)
    else:
        print(f"best penalty {ev.state.best_penalty:.3f} after {ev.state.generation} generations; "
              f"parameters in {ev.out / 'best.json'}")
    return 0
