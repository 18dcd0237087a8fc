"""The offline EA run (thesis Fig 4.5): generations, checkpoints, resume.

A run lives in a directory:

- ``checkpoint.json``: everything needed to continue (config, scenario overrides, the
  current population and its penalties, the history), written atomically after every
  generation (write a temporary file, fsync, rename);
- ``history.csv``: generation, best, mean, worst penalty, wall seconds, and every
  ``PROBE_EVERY`` generations (and the last) ``best_reached``: the share of the robots
  the best set so far brings to the (last) goal on ``PROBE_ENVS`` held-out environments,
  so a reader sees whether the run saturated in the task's own measure;
- ``best.json``: the best genome so far as a parameter file with its provenance.

Randomness: generation g draws from ``rng.generator(seed, g, PURPOSE)``, and the n
environment instances are fixed for the whole run (Fig 4.5: "generate n random
instances of environments" before the first generation). So a run killed after
generation g and resumed gives bit for bit the same populations as an unbroken run.
"""

from __future__ import annotations

import csv
import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np

from agents import params, rng
from agents.law_registry import spec_for
from observer.ea import EAConfig, next_generation, random_population
from observer.fitness import Weights, evaluate_task, get_fitness, reached
from observer.stepping import run_to_end
from world import scenario as scenario_mod
from world.engine import BatchEngine

CHECKPOINT = "checkpoint.json"
FORMAT = 1
PROBE_EVERY = 5  # generations between two probes of the best set (and the last one)
PROBE_ENVS = 10  # held-out environments of a probe (their own seeds, not the training's)


class EvolutionError(ValueError):
    """A run directory that cannot be resumed; the message is one line."""


@dataclass
class EvolutionState:
    generation: int  # populations evaluated so far (1 = the initial one)
    population: np.ndarray  # (P, G)
    penalty: np.ndarray  # (P,)
    history: list[dict] = field(default_factory=list)
    best: np.ndarray | None = None
    best_penalty: float = float("inf")


def _env_seeds(seed: int, n: int) -> list[int]:
    return [rng.derive_seed(seed, j, rng.PURPOSE["scenario"]) for j in range(n)]


def probe_seeds(seed: int, n: int = PROBE_ENVS) -> list[int]:
    """The held-out environments of the run's probes (never the training instances)."""
    return [rng.derive_seed(seed, j, rng.PURPOSE["probe"]) for j in range(n)]


def reached_share(scenario, genome: np.ndarray, seeds: list[int]) -> float:
    """Mean share of the robots that one genome ``(G,)`` brings to the goal (the corridor:
    the last stage's survivors) on the environments ``seeds``; one thread, this process."""
    eng = run_to_end(BatchEngine(scenario, seeds, np.asarray(genome, np.float64)))
    return float(reached(eng).mean() / eng.N)


def _chunks(p: int, workers: int, envs: int) -> list[slice]:
    """Split P individuals into tasks of about 200 environments, at least 2 per worker,
    and a multiple of the worker count so the last round keeps every worker busy (9
    tasks on 2 workers left one idle ~10% of a generation). Every step of a task costs
    the engine's Python a fixed time whatever the task's size, while the kernel's own
    cost per robot-step is the same at 50 environments as at 200: larger tasks are
    faster, and two per worker keep a slow one from idling the other worker long."""
    workers = max(1, workers)
    tasks = max(2 * workers, math.ceil(p * max(1, envs) / 200))
    tasks = min(p, math.ceil(tasks / workers) * workers)
    base, extra = divmod(p, tasks)  # sizes differ by at most one
    bounds = np.cumsum([0] + [base + (t < extra) for t in range(tasks)])
    return [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


def _key(genome: np.ndarray) -> bytes:
    """The memo key of a genome ``(G,)``: its exact float64 bytes."""
    return np.ascontiguousarray(genome, np.float64).tobytes()


def read_bounds(law: str, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Bounds from a JSON file ``{allele: [low, high]}``; alleles not named keep the
    thesis bounds; every bound must lie inside the thesis bounds."""
    spec = spec_for(law)
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise EvolutionError(f"{path}: cannot read bounds file ({exc})") from None
    if not isinstance(doc, dict):
        raise EvolutionError(f"{path}: expected an object {{allele: [low, high]}}")
    low, high = spec.low.copy(), spec.high.copy()
    for name, pair in doc.items():
        if name not in spec.names:
            raise EvolutionError(f"{path}: unknown allele {name!r} for law {law} "
                                 f"(alleles: {', '.join(spec.names)})")
        i = spec.names.index(name)
        ok = (isinstance(pair, list) and len(pair) == 2
              and all(isinstance(v, (int, float)) for v in pair))
        if not ok or not spec.low[i] <= pair[0] <= pair[1] <= spec.high[i]:
            raise EvolutionError(f"{path}: {name} bounds {pair!r} must be [low, high] inside "
                                 f"[{spec.low[i]:g}, {spec.high[i]:g}]")
        low[i], high[i] = float(pair[0]), float(pair[1])
    return low, high


def world_facts(sc) -> dict:
    """The training world's facts a reader of a parameter set needs (what the rules
    learned to cope with): kind, size, obstacles, speed, obstructed perception."""
    return {"kind": sc.world_kind, "width": sc.world_width, "height": sc.world_height,
            "robots": sc.robots_count, "obstacles": sc.obstacles_count,
            "obstacle_radius": sc.obstacles_radius, "vmax": sc.robots_vmax,
            "occlusion": bool(sc.obstacles_occlusion), "steps": sc.world_steps,
            "goal_model": sc.goal_model}


class Evolution:
    """One EA run: ``law``, a scenario with ``overrides``, an :class:`EAConfig`, a seed."""

    def __init__(self, out: Path, law: str, cfg: EAConfig, seed: int,
                 scenario: str = "field", overrides: dict | None = None,
                 weights: Weights | None = None, command: str = "",
                 bounds: tuple[np.ndarray, np.ndarray] | None = None, fitness: str = "thesis",
                 origin: dict | None = None):
        cfg.validate()
        get_fitness(fitness)  # unknown: FitnessError now, not in a worker later
        self.fitness = fitness
        self.out = Path(out)
        self.law, self.cfg, self.seed = law, cfg, int(seed)
        self.scenario_name = scenario
        self.overrides = dict(overrides or {})
        self.overrides["controller_law"] = law
        self.scenario = scenario_mod.load(scenario, **self.overrides)
        # the goal model the rules are evolved under, in the provenance and checkpoint:
        # rules do not transfer between models, and a resume must not change it
        self.overrides.setdefault("goal_model", self.scenario.goal_model)
        self.weights = Weights() if weights is None else weights
        self.command = command
        # the code the run started from (commit, dirty), given by the CLI: kept in every
        # best.json so a shipped parameter set names the code that evolved it
        self.origin = dict(origin or {})
        self.spec = spec_for(law)
        self.low, self.high = (self.spec.low, self.spec.high) if bounds is None else bounds
        self.env_seeds = _env_seeds(self.seed, cfg.envs)
        self.state: EvolutionState | None = None
        # genome bytes -> penalty. A penalty is a pure function of the genome (fixed
        # environments, deterministic engine, every run independent of its batch), so an
        # unchanged copy (no crossover, no mutation: about one child in eight at thesis
        # scale, measured) is looked up, not run again. Not saved: a resumed run
        # refills it from the checkpoint's last generation and gets the same numbers.
        self.memo: dict[bytes, float] = {}
        self.evaluated = 0  # genomes actually run in this process
        self._recorded = 0

    # ---------------------------------------------------------------- persistence
    def _doc(self) -> dict:
        s = self.state
        return {
            "format": FORMAT, "law": self.law, "seed": self.seed, "config": self.cfg.to_dict(),
            "scenario": self.scenario_name, "overrides": self.overrides,
            "weights": self.weights.to_dict(), "command": self.command,
            "bounds": [self.low.tolist(), self.high.tolist()], "fitness": self.fitness,
            "generation": s.generation, "population": s.population.tolist(),
            "penalty": s.penalty.tolist(), "history": s.history,
            "best": None if s.best is None else s.best.tolist(), "best_penalty": s.best_penalty,
        }

    def save(self) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        tmp = self.out / (CHECKPOINT + ".tmp")
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(self._doc(), fh)
            fh.flush()
            os.fsync(fh.fileno())
        tmp.replace(self.out / CHECKPOINT)
        self._write_history()
        params.write(self.out / "best.json", self.law, self.state.best, self.provenance())

    def _write_history(self) -> None:
        tmp = self.out / "history.csv.tmp"
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(["generation", "best", "mean", "worst", "best_so_far", "seconds",
                        "evaluated", "best_reached"])
            for h in self.state.history:
                w.writerow([h["generation"], h["best"], h["mean"], h["worst"], h["best_so_far"],
                            h["seconds"], h.get("evaluated", ""), h.get("best_reached", "")])
        tmp.replace(self.out / "history.csv")

    def provenance(self) -> dict:
        return {
            "kind": "evolved", "command": self.command, "seed": self.seed, "law": self.law,
            "scenario": self.scenario_name, "overrides": self.overrides,
            "world": world_facts(self.scenario), **self.origin,
            "config": self.cfg.to_dict(), "weights": self.weights.to_dict(),
            "fitness": self.fitness,
            "bounds": {n: [float(lo), float(hi)] for n, lo, hi in
                       zip(self.spec.names, self.low, self.high)},
            "generations_done": self.state.generation, "best_penalty": self.state.best_penalty,
            "best_per_generation": [h["best"] for h in self.state.history],
            "mean_per_generation": [h["mean"] for h in self.state.history],
            "best_reached": {str(h["generation"]): h["best_reached"]
                             for h in self.state.history if "best_reached" in h},
        }

    @classmethod
    def resume(cls, out: Path, generations: int | None = None) -> Evolution:
        """Reopen a run directory; ``generations`` may extend the run."""
        path = Path(out) / CHECKPOINT
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise EvolutionError(f"{out}: no {CHECKPOINT} (not an evolve run directory)") from None
        except (OSError, json.JSONDecodeError) as exc:
            raise EvolutionError(f"{path}: unreadable checkpoint ({exc})") from None
        if doc.get("format") != FORMAT:
            raise EvolutionError(f"{path}: checkpoint format {doc.get('format')}, "
                                 f"expected {FORMAT}")
        cfg = EAConfig(**doc["config"])
        if generations is not None:
            cfg = EAConfig(**{**doc["config"], "generations": generations})
        ev = cls(out, doc["law"], cfg, doc["seed"], doc["scenario"], doc["overrides"],
                 Weights(**doc["weights"]), doc["command"],
                 tuple(np.array(b) for b in doc["bounds"]), doc.get("fitness", "thesis"))
        ev.state = EvolutionState(
            generation=int(doc["generation"]), population=np.array(doc["population"]),
            penalty=np.array(doc["penalty"]), history=list(doc["history"]),
            best=None if doc["best"] is None else np.array(doc["best"]),
            best_penalty=float(doc["best_penalty"]))
        ev._remember(ev.state.population, ev.state.penalty)
        return ev

    # ---------------------------------------------------------------- running
    def _evaluate(self, evaluator, genomes: np.ndarray) -> np.ndarray:
        """Mean penalty ``(P,)`` of genomes ``(P, G)``; each distinct unseen genome runs once."""
        keys = [_key(g) for g in genomes]
        todo: dict[bytes, int] = {}
        for i, k in enumerate(keys):
            if k not in self.memo and k not in todo:
                todo[k] = i
        if todo:
            fresh = genomes[list(todo.values())]
            parts = _chunks(len(fresh), evaluator.workers, len(self.env_seeds))
            tasks = [(self.scenario, fresh[s], self.env_seeds, self.weights, self.fitness)
                     for s in parts]
            results = evaluator.map(evaluate_task, tasks)
            penalty = np.concatenate(results, axis=0).mean(axis=1)
            self.memo.update(zip(todo, penalty.tolist()))
            self.evaluated += len(todo)
        return np.array([self.memo[k] for k in keys])

    def _remember(self, population: np.ndarray, penalty: np.ndarray) -> None:
        for g, v in zip(population, penalty.tolist()):
            self.memo[_key(g)] = v

    def _record(self, started: float) -> None:
        s = self.state
        i = int(np.argmin(s.penalty))
        if s.penalty[i] < s.best_penalty:
            s.best, s.best_penalty = s.population[i].copy(), float(s.penalty[i])
        s.history.append({
            "generation": s.generation, "best": float(s.penalty.min()),
            "mean": float(s.penalty.mean()), "worst": float(s.penalty.max()),
            "best_so_far": s.best_penalty, "seconds": round(time.monotonic() - started, 3),
            "evaluated": self.evaluated - self._recorded,
        })
        self._recorded = self.evaluated
        g = s.generation
        if g == 1 or g % PROBE_EVERY == 0 or g >= self.cfg.generations:
            threads = numba.get_num_threads()
            numba.set_num_threads(1)
            try:  # a pure function of the best set: a resumed run probes the same
                s.history[-1]["best_reached"] = reached_share(self.scenario, s.best,
                                                              probe_seeds(self.seed))
            finally:
                numba.set_num_threads(threads)

    @property
    def finished(self) -> bool:
        return self.state is not None and self.state.generation >= self.cfg.generations

    def run(self, evaluator, progress: Callable[[dict], None] | None = None,
            stop: Callable[[], bool] | None = None) -> EvolutionState:
        """Run (or continue) to ``cfg.generations``; checkpoint after each generation."""
        low, high = self.low, self.high
        if self.state is None:
            t0 = time.monotonic()
            pop = random_population(rng.generator(self.seed, 0, rng.PURPOSE["ea_init"]),
                                    self.cfg.population, low, high)
            self.state = EvolutionState(1, pop, self._evaluate(evaluator, pop))
            self._record(t0)
            self.save()
            if progress:
                progress(self.state.history[-1])
        while not self.finished and not (stop and stop()):
            t0 = time.monotonic()
            s = self.state
            g = rng.generator(self.seed, s.generation, rng.PURPOSE["selection"])
            pop, elites = next_generation(g, s.population, s.penalty, self.cfg, low, high)
            penalty = np.empty(len(pop))
            order = np.argsort(s.penalty, kind="stable")
            penalty[:elites] = s.penalty[order[:elites]]
            penalty[elites:] = self._evaluate(evaluator, pop[elites:])
            self.state = EvolutionState(s.generation + 1, pop, penalty, s.history, s.best,
                                        s.best_penalty)
            self._record(t0)
            self.save()
            if progress:
                progress(self.state.history[-1])
        return self.state
