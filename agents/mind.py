"""The robot's mind: one pure step function over arrays with a leading robot axis.

``mind_step(state, perception, inbox, tick, config) -> (state, command, outbox)``

The batch engine calls it for B*N robots at once, an agent process for one robot, the
Maxelbot body for one robot on hardware; the code is the same. It does no I/O.

The physics controller (Fig 3.4): damp the velocity by the friction, add the forces
from sensed robots, obstacles and the goal, ``dv = dt F / m``, clamp the speed to Vmax.
The result is the velocity command; the body (the world, or the motors) moves.

Friction decision (SPEC §1): ``v <- (1 - Fr) v``: Fr is the *amount* of damping, as the
text and the physicomimetics NetLogo models say (Fig 3.4's ``FR = 0.9`` is Fr = 0.1 here).

Summation order is fixed (robots by ascending id, then obstacles by ascending index,
then the goal) and every expression is written exactly as in ``world.kernel.step`` so the
compiled kernel reproduces this function bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from agents import laws
from agents.genome import LENNARD_JONES
from agents.law_registry import spec_for
from agents.mind_one import control_one
from agents.perception import Perception

SQRT2 = float(np.sqrt(2.0))
HEXAGONAL = 0
SQUARE = 1
FORMATIONS = {"hexagonal": HEXAGONAL, "square": SQUARE}


@dataclass(frozen=True)
class MindConfig:
    """Constants shared by every robot of a run (from the scenario).

    law: ``genome.NEWTONIAN`` or ``genome.LENNARD_JONES``; desired: R in units;
    formation: ``HEXAGONAL`` or ``SQUARE`` (two spins: unlike rest at R, like at √2 R);
    vmax: units/tick; dt: ticks per step; mass: robot mass;
    obstacle_margin: obstacles are sensed up to ``radius + margin`` (20, or 25 with the
    safety zone); safety_zone: inside ``radius + 10`` the obstacle repels with fmax.
    learner: the DAEDALUS learner's ``agents.learner.LearnerConfig``, another learner's
    ``agents.learner_registry.LearnerChoice`` (name, settings), or None for a
    fixed-rules robot (``learner_registry.learner_config(name, settings)`` builds one).
    """

    law: int = LENNARD_JONES
    desired: float = 50.0
    formation: int = HEXAGONAL
    vmax: float = 20.0
    dt: float = 1.0
    mass: float = 1.0
    obstacle_margin: float = 20.0
    safety_zone: bool = False
    learner: object | None = None
    goal_model: int = laws.GOAL_PARTICLE

    def __post_init__(self):
        if self.goal_model not in laws.GOAL_MODELS.values():
            raise ValueError(f"goal_model must be one of {sorted(laws.GOAL_MODELS.values())} "
                             f"({', '.join(laws.GOAL_MODELS)}), got {self.goal_model!r}")


@dataclass
class MindState:
    """Per-robot state, leading axis N.

    ids: ``(N,)`` int64 robot ids (keys of randomness and messages); seed: run seed;
    rules: ``(N, G)`` force-law genome of each robot; spin: ``(N,)`` int8;
    worthiness: ``(N,)`` self-worth (DAEDALUS, starts at 1000);
    mutation_rate: ``(N,)`` fraction of each allele's range used as mutation sigma;
    rules_version: ``(N,)`` int64, bumped whenever the rules change;
    learner: the learner's per-robot arrays: ``agents.learner_state.LearnerArrays``
    for DAEDALUS, a user learner's dict of arrays, empty without a learner.
    """

    ids: np.ndarray
    seed: int
    rules: np.ndarray
    spin: np.ndarray
    worthiness: np.ndarray
    mutation_rate: np.ndarray
    rules_version: np.ndarray
    learner: object = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.ids.shape[0]

    def select(self, index) -> MindState:
        """A copy holding only the robots at ``index`` (array or slice)."""
        return replace(
            self,
            ids=self.ids[index].copy(),
            rules=self.rules[index].copy(),
            spin=self.spin[index].copy(),
            worthiness=self.worthiness[index].copy(),
            mutation_rate=self.mutation_rate[index].copy(),
            rules_version=self.rules_version[index].copy(),
            # a DAEDALUS mind's LearnerArrays or a user learner's dict: rebuilt alike
            learner=type(self.learner)(**{k: v[index].copy() for k, v in self.learner.items()}),
        )


def initial_state(
    ids: np.ndarray, seed: int, rules: np.ndarray, spin: np.ndarray | None = None,
    mutation_rate: np.ndarray | float = 0.0, worthiness: float = 1000.0,
) -> MindState:
    """A fresh state for robots ``ids`` (``(N,)``) with rules ``(N, G)``."""
    ids = np.asarray(ids, dtype=np.int64)
    n = ids.shape[0]
    return MindState(
        ids=ids,
        seed=int(seed),
        rules=np.array(rules, dtype=np.float64).reshape(n, -1),
        spin=np.zeros(n, np.int8) if spin is None else np.asarray(spin, np.int8),
        worthiness=np.full(n, float(worthiness)),
        mutation_rate=np.broadcast_to(np.asarray(mutation_rate, np.float64), (n,)).copy(),
        rules_version=np.zeros(n, np.int64),
    )


def norm(v: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis, summed in axis order (matches the kernel)."""
    r2 = v[..., 0] * v[..., 0]
    for k in range(1, v.shape[-1]):
        r2 = r2 + v[..., k] * v[..., k]
    return np.sqrt(r2)


def _accumulate(force: np.ndarray, contrib: np.ndarray) -> np.ndarray:
    """``force - contrib[:, 0] - contrib[:, 1] - ...`` in that order (exact, like the kernel).

    force: ``(N, D)``; contrib: ``(N, K, D)``. One robot is summed with Python floats
    (the same IEEE operations, without numpy's per-call cost).
    """
    n, k, dim = contrib.shape
    if k == 0:
        return force
    if n == 1:
        out = force[0].tolist()
        for row in contrib[0].tolist():
            for c in range(dim):
                out[c] = out[c] - row[c]
        return np.array([out])
    for j in range(k):
        force = force - contrib[:, j, :]
    return force


def net_force(cfg: MindConfig, rules: np.ndarray, spin: np.ndarray, p: Perception) -> np.ndarray:
    """Sum of virtual forces ``(N, D)`` from the perceived robots, obstacles and goal.

    Each contribution is ``-(f / r) rel`` with f the clamped magnitude (positive =
    repulsive); contributions are summed robots first (ascending id), then obstacles
    (ascending index), then the goal.
    """
    law = cfg.law
    n, dim = p.velocity.shape
    g = rules[:, None, :]  # (N, 1, G) broadcast over neighbours
    force = np.zeros((n, dim))

    rel = p.robot_rel
    r = norm(rel)  # (N, K)
    ok = (p.robot_id >= 0) & (r > 0.0)
    r_safe = np.where(ok, r, 1.0)
    desired = np.full(r.shape, cfg.desired)
    if cfg.formation == SQUARE:
        desired = np.where(p.robot_spin == spin[:, None], SQRT2 * cfg.desired, desired)
    f = np.where(ok, laws.robot_robot(law, g, r_safe, desired), 0.0)
    force = _accumulate(force, (f * (1.0 / r_safe))[..., None] * rel)

    rel = p.obstacle_rel
    radius = p.obstacle_radius
    r = norm(rel)
    ok = (radius > 0.0) & (r > 0.0)
    r_safe = np.where(ok, r, 1.0)
    sense = radius + cfg.obstacle_margin
    inner = radius + 10.0 if cfg.safety_zone else np.zeros(radius.shape)
    f = np.where(ok, laws.obstacle_robot(law, g, r_safe, sense, inner), 0.0)
    force = _accumulate(force, (f * (1.0 / r_safe))[..., None] * rel)

    r = norm(p.goal)
    ok = r > 0.0
    r_safe = np.where(ok, r, 1.0)
    f = np.where(ok, laws.goal_robot(law, rules, r_safe, np.full(n, cfg.desired),
                                        cfg.goal_model), 0.0)
    return force - (f * (1.0 / r_safe))[:, None] * p.goal


def control(cfg: MindConfig, rules: np.ndarray, spin: np.ndarray, p: Perception) -> np.ndarray:
    """Velocity command ``(N, D)`` in units/tick (Fig 3.4). Inactive robots stop."""
    if p.velocity.shape[0] == 1:  # an agent process: the same arithmetic, Python floats
        return control_one(cfg, rules, spin, p)
    force = net_force(cfg, rules, spin, p)
    fr = rules[:, spec_for(cfg.law).friction_index]
    v = (1.0 - fr)[:, None] * p.velocity
    v = v + cfg.dt * force / cfg.mass
    speed = norm(v)
    fast = speed > cfg.vmax
    v = np.where(fast[:, None], v * cfg.vmax / np.where(fast, speed, 1.0)[:, None], v)
    return np.where(p.active[:, None], v, 0.0)


def mind_step(state: MindState, perception: Perception, inbox, tick: int, cfg: MindConfig):
    """One tick of N minds: learn (if a learner is configured), then control.

    Returns ``(state, command (N, D), outbox)``; the outbox is None without a learner.
    The learner is the one ``cfg.learner`` names (``agents.learner_registry``).
    """
    outbox = None
    if cfg.learner is not None:
        # lazy: the learner (about 25 ms) loads only when a world names one
        from agents.learner_registry import learn  # dispatches by cfg.learner

        state, outbox = learn(state, perception, inbox, tick, cfg)
    command = control(cfg, state.rules, state.spin, perception)
    return state, command, outbox
