"""Options and setup shared by ``daedalus world`` and ``daedalus run``."""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

from agents.learner_kinds import LEARNERS
from agents.protocol.keys import DEFAULT_RUN, check_run
from daedalus.cli.common import non_negative_int, positive_int, scenario_overrides
from daedalus.cli.errors import UserError


def add_learner_options(p: argparse.ArgumentParser, default: str = "none") -> None:
    """DAEDALUS options (agents/learner.py): which learner, which mutation rates."""
    g = p.add_argument_group("DAEDALUS online learning")
    g.add_argument("--learner", choices=LEARNERS, default=default,
                   help="none: fixed rules; obstacle: copy better neighbours' obstacle-robot "
                        "rules (Ch. 6.4); mutate: stuck robots mutate (Ch. 6.5); receive: stuck "
                        f"robots receive a moving neighbour's robot-robot rules (Ch. 7); "
                        f"default {default}")
    g.add_argument("--mutation", default="0.05",
                   help="mutation rate of every robot (e.g. 0.05) or 'heterogeneous' "
                        "(five groups 1/3/5/7/9%%)")
    g.add_argument("--extended", action="store_true",
                   help="extended heterogeneous: the mutation rate travels with the rules")
    g.add_argument("--init-rate", type=float, default=0.01,
                   help="each robot starts from the rules mutated at this rate")
    g.add_argument("--warn", action="store_true", help="beyond the thesis: warn of harmful rates")
    g.add_argument("--credit", action="store_true",
                   help="beyond the thesis: credit trickles back to teachers")
    g.add_argument("--gas", action="store_true",
                   help="beyond the thesis: a gas-like law to escape traps")
    g.add_argument("--patience", type=int, default=None,
                   help="ticks a robot waits (since its stage began or its rules last "
                        "changed) before it may count as stuck and panic (default 30)")
    g.add_argument("--mutation-reading", choices=("range", "per-allele"), default=None,
                   help="per-allele (default, Fig 4.2): each allele with probability rate "
                        "gets N(0, allele-sigma x range); range (beyond the text): every "
                        "allele of the block gets N(0, rate x range)")
    g.add_argument("--allele-sigma", type=float, default=None,
                   help="per-allele reading: the fixed sigma, a fraction of each allele's "
                        "range (the thesis gives none; default 0.1, chosen by the sweep "
                        "rule of docs/physics.md)")
    g.add_argument("--mutate-received", action="store_true",
                   help="beyond the text: received rules are mutated at the receiver's "
                        "rate (the thesis' robots receive them as they are)")
    g.add_argument("--left-behind-cost", type=float, default=None,
                   help="worthiness lost per neighbour left behind while moving toward the "
                        "goal (thesis 1140; default 1, the unit of the stuck cost; 0: off)")
    g.add_argument("--learner-plugin", metavar="NAME",
                   help="a learner of your own instead of DAEDALUS: a registered name, an "
                        "entry point (group daedalus.learners) or package.module:attr "
                        "(docs/api.md); agents import a module:attr only if DAEDALUS_LEARNERS "
                        "lists it (daedalus run allows it for the agents it starts)")
    g.add_argument("--learner-settings", metavar="JSON", default=None,
                   help="the settings of --learner-plugin as a JSON object, e.g. "
                        "'{\"every\": 5}'")


# DAEDALUS's own options: they mean nothing to a learner of a user's
_DAEDALUS_ONLY = ("extended", "warn", "credit", "gas", "patience", "mutation_reading",
                  "allele_sigma", "mutate_received", "left_behind_cost")


def _plugin_learner(args):
    """The ``MindConfig.learner`` of ``--learner-plugin`` (UserError, one line, if bad)."""
    import json

    from agents.learner_registry import LearnerError, learner_config

    given = [f"--{o.replace('_', '-')}" for o in _DAEDALUS_ONLY
             if getattr(args, o, None) not in (None, False)]
    if given:
        raise UserError(f"--learner-plugin replaces DAEDALUS; {', '.join(given)} "
                        "belong to DAEDALUS: drop them")
    try:
        settings = json.loads(args.learner_settings) if args.learner_settings else {}
    except ValueError as exc:
        raise UserError(f"--learner-settings: not JSON ({exc})") from None
    if not isinstance(settings, dict):
        raise UserError("--learner-settings: a JSON object of settings, e.g. '{\"every\": 5}'")
    try:
        return learner_config(args.learner_plugin, settings)
    except (LearnerError, ValueError, TypeError) as exc:
        raise UserError(f"--learner-plugin {args.learner_plugin}: {exc}") from None


def learner_setup(args, sc):
    """``(OnlineSetup, LearnerConfig | None)`` from the DAEDALUS options."""
    from agents import params
    from agents.learner_kinds import SWITCHES, learner_of
    from world.online import OnlineSetup

    scheme = args.mutation
    if scheme != "heterogeneous":
        try:
            scheme = float(scheme)
        except ValueError:
            raise UserError(f"--mutation {args.mutation!r}: a rate like 0.05, or heterogeneous"
                            ) from None
        if not 0.0 <= scheme <= 1.0:
            raise UserError(f"--mutation {scheme}: a rate must be in [0, 1]")
    if not 0.0 <= args.init_rate <= 1.0:
        raise UserError(f"--init-rate {args.init_rate}: must be in [0, 1]")
    kind = args.learner
    lc = None
    if getattr(args, "learner_plugin", None):
        lc = _plugin_learner(args)
        kind = "plugin"
    elif getattr(args, "learner_settings", None):
        raise UserError("--learner-settings needs --learner-plugin")
    elif kind != "none":
        extra = {name: getattr(args, opt) for name, opt in (
            ("patience", "patience"), ("mutation", "mutation_reading"),
            ("allele_sigma", "allele_sigma"), ("left_behind_cost", "left_behind_cost"))
            if getattr(args, opt, None) is not None}
        if getattr(args, "mutate_received", False):
            extra["mutate_received"] = True
        try:
            lc = learner_of(kind, [s for s in SWITCHES if getattr(args, s)],
                            extended=args.extended, **extra)
        except ValueError as exc:
            raise UserError(f"learner options: {exc}") from None
    base = params.load(sc.controller_law, sc.controller_rules)
    init = args.init_rate if kind != "none" else 0.0
    return OnlineSetup(base, lc, scheme, init), lc


def add_world_options(p: argparse.ArgumentParser, *, default_scenario: str,
                      learner_default: str = "none") -> None:
    p.add_argument("--scenario", default=default_scenario,
                   help=f"built-in scenario or .toml file (default: {default_scenario})")
    p.add_argument("--seed", type=int, default=None,
                   help="run seed (default: the scenario's [world] seed, 1 unless set); the "
                        "world is run 0 of `daedalus batch --seed` with it")
    p.add_argument("--steps", type=positive_int, default=None, help="steps allowed per stage")
    p.add_argument("--law", choices=["lj", "newtonian"], default=None, help="force law")
    p.add_argument("--rules", default=None, help="parameter set name or JSON file")
    p.add_argument("--obstacles", type=non_negative_int, default=None, help="obstacles per stage")
    p.add_argument("--run", default=None,
                   help="run name used in key expressions (default: the run directory's "
                        "name; agents "
                        "and launchers without --run join the only world on the router)")
    p.add_argument("--run-dir", default=None, help="directory for the record and summary")
    p.add_argument("--deadline", type=float, default=2.0,
                   help="lockstep: seconds a tick waits for stragglers before they coast")
    p.add_argument("--death-after", type=float, default=10.0,
                   help="seconds a joined agent may stay silent before the world records its "
                        "death, whatever its Zenoh lease says (default 10)")
    p.add_argument("--checkpoint-every", type=float, default=1.0, metavar="SECONDS",
                   help="seconds between the world's checkpoints in its run directory, "
                        "what --resume continues from (default 1; 0: none)")
    p.add_argument("--rate", type=float, default=None,
                   help="real-time mode: ticks per second regardless of stragglers")
    p.add_argument("--max-ticks", type=positive_int, default=None,
                   help="stop after this many ticks")
    p.add_argument("--join-timeout", type=float, default=90.0,
                   help="seconds to wait for the agents before tick 0")
    p.add_argument("--abandoned-after", type=float, default=30.0, metavar="SECONDS",
                   help="end the run this long after its last agent left, unless one "
                        "rejoins (default 30; 0: never)")
    add_learner_options(p, default=learner_default)


def scenario_of(args, robots: int | None):
    """The scenario with the command line's overrides. ``args.seed`` is resolved here:
    ``--seed`` wins over the scenario's ``[world] seed``, which applies without it (so
    the run directory, config and record all name the seed that ran). ``--run`` is
    checked here too, before a run directory exists."""
    from world import scenario

    if args.run is not None:
        try:
            check_run(args.run)
        except ValueError as exc:
            raise UserError(str(exc)) from None
    over = scenario_overrides(args, ("law", "rules", "obstacles", "steps", "seed"))
    if robots is not None:
        over["robots_count"] = robots
    sc = scenario.load(args.scenario, **over)
    args.seed = sc.world_seed
    return sc


def make_run_dir(args, sc) -> Path:
    if args.run_dir:
        d = Path(args.run_dir)
    else:
        d = Path("runs") / f"{time.strftime('%Y%m%d-%H%M%S')}-{sc.world_name}-s{args.seed}"
    if d.exists() and not d.is_dir():
        raise UserError(f"--run-dir {d}: a file is there; give a directory (new, or a run's)")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"--run-dir {d}: cannot create it ({exc.strerror or exc})") from None
    return d


def world_options(args, sc, *, listen=None, connect=None, expected: int, run_dir: Path | None,
                  bare: bool = False, zenoh_kwargs=None):
    from observer.batch import env_seeds
    from world.online import start_rules
    from world.process import WorldOptions

    setup, learner = learner_setup(args, sc)
    seed = env_seeds(args.seed, 1)[0]
    rules, rates = start_rules(sc, setup, seed)

    check_world_args(args)
    return WorldOptions(
        scenario=sc, run=args.run or run_name_of(run_dir), seed=seed,
        rules=rules, mutation_rates=rates, learner=learner, listen=listen,
        connect=connect, expected=expected, join_timeout=args.join_timeout,
        deadline=args.deadline, death_after=args.death_after, rate=args.rate,
        max_ticks=args.max_ticks, run_dir=run_dir, checkpoint_every=args.checkpoint_every,
        bare=bare, zenoh_kwargs=zenoh_kwargs or {}, abandoned_after=args.abandoned_after,
    )


def run_name_of(run_dir: Path | None) -> str:
    """A run's default name: its run directory's, in the characters a key allows (two
    runs never share one by default); the directory-less fall back to DEFAULT_RUN."""
    if run_dir is None:
        return DEFAULT_RUN
    name = re.sub(r"[^A-Za-z0-9_.-]", "-", Path(run_dir).resolve().name)[-64:].strip("-.")
    return name or DEFAULT_RUN


def check_world_args(args) -> None:
    """The world's numbers, checked before anything is created (one line each)."""
    if not args.death_after > 0:
        raise UserError(f"--death-after {args.death_after:g}: give a number of seconds > 0")
    if not args.join_timeout > 0:
        raise UserError(f"--join-timeout {args.join_timeout:g}: give a number of seconds > 0")
    if not args.deadline > 0:
        raise UserError(f"--deadline {args.deadline:g}: give a number of seconds > 0")
    if args.rate is not None and not args.rate > 0:
        raise UserError(f"--rate {args.rate:g}: give ticks per second > 0 (or leave it out "
                        "for lockstep)")
    if not args.checkpoint_every >= 0:
        raise UserError("--checkpoint-every must be 0 (no checkpoints) or positive")
    if not args.abandoned_after >= 0:
        raise UserError(f"--abandoned-after {args.abandoned_after:g}: give 0 (never) or "
                        "a number of seconds")


def summary_of(run_dir: Path, stats, extra: dict | None = None) -> dict:
    """Final metrics of a run, computed from its record (the same code as batch)."""
    from observer.metrics import from_record
    from world.record import read

    rec = read(run_dir)
    m = from_record(rec)
    out = {
        "collisions": m.collisions, "connectivity": m.connectivity,
        "reachability": m.reachability, "time_to_goal": m.time_to_goal, "ticks": m.ticks,
        "agents_alive": int(rec.end["agents_alive"]) if rec.end else None,
        "invalid_messages": stats.invalid_total, "invalid_by_reason": dict(stats.invalid),
        "survivors": m.survivors, "damaged_survivors": m.damaged_survivors,
        "joins": stats.joins, "rejoins": stats.rejoins, "deaths": stats.deaths,
        "coasted": stats.coasted, "late_actions": stats.late, "state": stats.state,
        "complete_ticks": stats.complete, "overruns": stats.overruns,
        "stopped_by": (rec.end or {}).get("reason") or None,
        "record_torn": rec.torn, "run_dir": str(run_dir),
        "world_ticks": stats.ticks, "mean_ticks_per_s": round(stats.mean_tick_rate, 1),
    }
    if extra:
        out.update(extra)
    return out


def log_into(run_dir: Path, name: str = "world.log") -> None:
    """The world's log lines (``daedalus.*`` loggers) also into ``run_dir/name``, beside
    the record: a run started by hand keeps what its world said."""
    import logging

    handler = logging.FileHandler(Path(run_dir) / name, encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(message)s"))
    logging.getLogger("daedalus").addHandler(handler)  # at the command's --log-level
