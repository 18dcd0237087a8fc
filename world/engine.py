"""The batch engine: B environments x N robots per step.

State is held as arrays with a leading batch axis (``pos: (B, N, D) float64``). Each
step either runs the compiled kernel (``mode="kernel"``: medium + controller + body in
one pass) or the reference path (``mode="reference"``: ``world.perceive`` ->
``agents.mind.mind_step`` -> ``world.body``), and a test holds the two equal bit for
bit. Environment ``b`` depends only on its own seed: the same environment gives the
same trajectory alone or inside a batch.

The scenario rules of the corridor (stages, robots left behind, repairs) are applied
by ``world.stages`` after each step; the learner, if any, runs inside the mind step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property

import numba
import numpy as np

from agents.genome import pad
from agents.law_registry import get_law, law_id, spec_for
from agents.laws import GOAL_MODELS
from agents.mind import FORMATIONS, SQUARE, MindConfig, MindState, initial_state, mind_step
from world import medium, stages
from world.body import BodyConfig, contacts, move
from world.generator import Layout, generate
from world.kernel import visible
from world.kernel.bodies import body_step
from world.kernel.choice import StepChooser
from world.kernel.factory import fused_step_for, wide_step_for
from world.kernel.geometry import wall_grids
from world.kernel.grids import connectivity, obstacle_grids, obstacle_hoods, same_rules
from world.kernel.inputs import (
    Body,
    Certificates,
    Forces,
    Obstacles,
    Outputs,
    Segments,
    Swarm,
    plain,
)
from world.kernel.sight import SIGHT_CAP_R, sight_cache, sight_cache_fits
from world.metrics_core import connectivity_stats
from world.perceive import perceive
from world.scenario import Scenario

# pairs x (obstacles + walls) of one environment the numpy medium handles (its largest
# array is about 16 bytes times this: 64 MB)
NUMPY_MEDIUM_MAX = 4_000_000
# an environment alone with at least this many robots steps over the threads
# (world.kernel.wide): the smallest of bench engine's lattices (1,000, 3,000, 10,000) at
# which the wide step on two threads beat the fused step on one (docs/physics.md)
WIDE_MIN_ROBOTS = 1000
KERNEL_STEPS = ("auto", "fused", "wide")


@dataclass
class StepResult:
    """What one step produced, per environment.

    tick: the tick just completed (1-based count of steps); lcc: ``(B,)`` largest
    connected component (active robots within 1.5 R) at the start of the step;
    at_goal: ``(B, N)`` after the move; inside/hit: ``(B, N)`` in an obstacle / entered
    one; dist_nbrs: ``(B, N)`` robots within 1.5 R; active: ``(B, N)``; stage: ``(B, N)``;
    closed: stages closed this step as ``(env, stage, survivors, damaged_survivors)``;
    done: ``(B,)`` environments finished.
    """

    tick: int
    lcc: np.ndarray
    at_goal: np.ndarray
    inside: np.ndarray
    hit: np.ndarray
    dist_nbrs: np.ndarray
    active: np.ndarray
    stage: np.ndarray
    closed: list
    done: np.ndarray


def mind_config(sc: Scenario, learner=None) -> MindConfig:
    return MindConfig(
        law=law_id(sc.controller_law),
        desired=sc.R,
        formation=FORMATIONS[sc.robots_formation],
        vmax=sc.robots_vmax,
        dt=sc.robots_dt,
        mass=sc.robots_mass,
        obstacle_margin=sc.obstacle_margin,
        safety_zone=sc.obstacles_safety_zone,
        learner=learner,
        goal_model=GOAL_MODELS[sc.goal_model],
    )


def body_config(sc: Scenario) -> BodyConfig:
    ext = np.array(sc.extent)
    return BodyConfig(
        vmax=sc.robots_vmax,
        dt=sc.robots_dt,
        friction=sc.robots_friction,
        walls=sc.world_walls,
        wall_low=np.zeros(sc.world_dimension),
        wall_high=ext,
        noise=sc.noise_actuation,
        robot_radius=sc.robots_radius,
        reach=sc.goal_radius,
    )


class BatchEngine:
    """B environments of one scenario.

    seeds: one seed per environment; rules: ``(G,)`` for every robot, or ``(B, N, G)``;
    minds: optional per-environment :class:`MindState` list (overrides rules; needed
    for learners); mode: ``"kernel"`` or ``"reference"``, or None (the default): the
    kernel when the scenario's law has one (the built-ins), else the reference path (a
    law of ``agents.law_registry``); visible_k: how many visible robot ids per robot the
    kernel reports in ``vis_ids`` (message routing; 0 = none); kernel_step: ``"auto"``
    (the default: on more than one numba thread, the fused step on one thread or the
    step on every thread, whichever is measured faster on the engine's own steps
    (``world.kernel.choice``); on every thread that is the wide step of
    ``world.kernel.wide`` for one environment of at least ``WIDE_MIN_ROBOTS`` robots
    without occlusion, else the fused step over the environments), ``"fused"`` or
    ``"wide"`` (that step on numba's threads); every choice gives the same results bit
    for bit.

    ``compiled_medium = False`` (a world's first ticks on a cold numba cache): the
    reference path's visibility and connectivity run in numpy (``world.medium``,
    ``world.metrics_core``), which equal the compiled ones bit for bit and need no
    compile; the grids are built at first use.
    """

    def __init__(self, scenario: Scenario, seeds, rules=None, *, minds=None, learner=None,
                 mode: str | None = None, visible_k: int | None = None,
                 kernel_step: str = "auto"):
        if mode not in (None, "kernel", "reference"):
            raise ValueError(f"mode must be 'kernel' or 'reference', got {mode!r}")
        if kernel_step not in KERNEL_STEPS:
            raise ValueError(f"kernel_step must be one of {', '.join(KERNEL_STEPS)}, "
                             f"got {kernel_step!r}")
        self.kernel_step = kernel_step
        law = get_law(scenario.controller_law)
        kernel = law.kernel is not None
        if mode == "kernel" and not kernel:
            raise ValueError(f"law {scenario.controller_law!r} has no compiled kernel; "
                             "use mode='reference' (or leave mode unset)")
        self.sc = scenario
        self.mode = mode if mode is not None else "kernel" if kernel else "reference"
        # the built-ins' step, or the one compiled for a user law's magnitude
        self._fused_step = fused_step_for(law) if self.mode == "kernel" else None
        self._law, self._wide_step = law, None
        self._chooser, self._chooser_threads = None, 0  # kernel_step="auto"'s measurements
        self.seeds = np.array([int(s) for s in seeds], dtype=np.int64)
        self.cfg = mind_config(scenario, learner)
        self.body = body_config(scenario)
        self.spec = spec_for(self.cfg.law)
        self.layouts: list[Layout] = [generate(scenario, int(s)) for s in self.seeds]
        b, n, d = len(self.seeds), scenario.robots_count, scenario.world_dimension
        self.B, self.N, self.D = b, n, d
        self.obstacles = np.stack([lay.obstacles for lay in self.layouts])  # (B, M, D)
        self.radii = np.stack([lay.radii for lay in self.layouts])  # (B, M)
        self.walls = np.stack([lay.walls for lay in self.layouts])  # (B, W, 4)
        self.wall_half = np.stack([lay.wall_radius for lay in self.layouts])  # (B, W)
        self.goals = np.stack([lay.goals for lay in self.layouts])  # (B, S, D)
        self.spin = np.stack([lay.spin for lay in self.layouts])  # (B, N)
        self.compiled_medium = True  # False: visibility and connectivity in numpy
        self.visible_k = 0 if visible_k is None else visible_k
        self.sight_cap = SIGHT_CAP_R * scenario.R  # units (world.kernel.sight)
        self._certify = True
        if minds is None:
            if rules is None:
                raise ValueError("give rules or minds")
            rules = np.asarray(rules, dtype=np.float64)
            if rules.ndim == 1:
                rules = np.broadcast_to(rules, (b, n, rules.shape[0]))
            self.spec.check(rules)
            minds = [initial_state(np.arange(n), int(s), rules[e], self.spin[e])
                     for e, s in enumerate(self.seeds)]
        self.minds: list[MindState] = minds
        self.reset()

    # ------------------------------------------------------------------ grids
    # Built at first use: a world ticking on the numpy medium needs none of them.
    @cached_property
    def _grid_reach(self) -> tuple[float, float, float]:
        """(obstacle cell, wall reach, near wall reach), units."""
        sc = self.sc
        rmax = self.radii.max() if self.radii.size else 0.0
        # One 3 x 3 scan must cover sensing at the old position and collisions at the new.
        travel = sc.robots_vmax * sc.robots_dt * (1.0 + 1e-6)
        cell = max(rmax + sc.obstacle_margin, rmax + sc.robots_radius + travel, 1.0)
        # walls: one list per cell of every wall within reach of sensing, of a collision
        # after a move, and of a line of sight (perception or radio) from that cell; and
        # a short one for sensing and collisions (fewer walls for each robot to test)
        reach = max(sc.obstacle_margin, sc.robots_radius + travel, sc.sensor_range,
                    sc.radio_range)
        return cell, reach, max(sc.obstacle_margin, sc.robots_radius + travel)

    @cached_property
    def ogrid(self):
        """The obstacles' static grid (``world.kernel.step.obstacle_grids``)."""
        rmax = self.radii.max() if self.radii.size else 0.0
        return obstacle_grids(self.obstacles, self.radii, self._grid_reach[0],
                                      self.sc.sensor_range + rmax)

    @cached_property
    def ohood(self):
        """The 3 x 3 neighbourhoods of :attr:`ogrid` (``world.kernel.grids.obstacle_hoods``)."""
        return obstacle_hoods(*self.ogrid)

    @cached_property
    def wgrid(self):
        """The walls' grid within reach of sensing, collisions and sight."""
        return wall_grids(self.walls, self.wall_half, self.sc.sensor_range,
                                  self._grid_reach[1])

    @cached_property
    def wgrid_near(self):
        """The walls' grid within reach of sensing and collisions."""
        near = self._grid_reach[2]
        return wall_grids(self.walls, self.wall_half, near, near)

    def numpy_medium_fits(self) -> bool:
        """Whether the numpy medium's arrays stay small (pairs x obstacles and walls of
        one environment at most :data:`NUMPY_MEDIUM_MAX`)."""
        pairs = self.N * (self.N - 1) // 2
        return pairs * (self.obstacles.shape[1] + self.walls.shape[1]) <= NUMPY_MEDIUM_MAX

    # ------------------------------------------------------------------ state
    def reset(self, env_index=None) -> None:
        """Reset every environment (None) or the ones listed to their start."""
        idx = range(self.B) if env_index is None else np.atleast_1d(env_index)
        if env_index is None:
            b, n, d = self.B, self.N, self.D
            self.pos = np.zeros((b, n, d))
            self.vel = np.zeros((b, n, d))
            self.inside = np.zeros((b, n), bool)
            self.hit = np.zeros((b, n), bool)
            self.damaged = np.zeros((b, n), bool)
            self.at_goal = np.zeros((b, n), bool)
            self.ever_at_goal = np.zeros((b, n), bool)
            self.stage = np.zeros((b, n), np.int64)
            self.active = np.ones((b, n), bool)
            self.stage_tick = np.zeros(b, np.int64)
            self.done = np.zeros(b, bool)
            self.tick = 0
            self._spare = None
            self._sight = None
            self._vis_sight = None
        self._goal_cache = None
        self._genomes = None
        for e in idx:
            self.pos[e] = self.layouts[e].start
            self.vel[e] = 0.0
            for arr in (self.inside, self.hit, self.damaged, self.at_goal, self.ever_at_goal):
                arr[e] = False
            self.stage[e] = 0
            self.active[e] = True
            self.stage_tick[e] = 0
            self.done[e] = False

    def goal_of_robots(self) -> np.ndarray:
        """``(B, N, D)`` each robot's current goal centre."""
        s = np.minimum(self.stage, self.goals.shape[1] - 1)
        return np.take_along_axis(self.goals, s[..., None], axis=1)

    def rules(self) -> np.ndarray:
        """``(B, N, G)`` every robot's current rules."""
        return np.stack([m.rules for m in self.minds])

    # ------------------------------------------------------------------ step
    def rules_changed(self) -> None:
        """Call after changing ``minds[e].rules`` so the kernel sees the new genomes."""
        self._genomes = None

    def step(self) -> StepResult:
        """Advance every live environment by one step (the minds run in this process)."""
        if self.cfg.learner is not None:
            raise ValueError("engines with a learner are driven by world.online")
        goal = self._goal()
        if self.mode == "kernel":
            return self._finish(*self._kernel_step(goal))
        commands = np.zeros((self.B, self.N, self.D))
        for e in range(self.B):
            p = self.perception(e, goal[e])
            self.minds[e], commands[e], _ = mind_step(self.minds[e], p, None, self.tick, self.cfg)
        return self.apply(commands, np.ones((self.B, self.N), bool))

    def apply(self, commands: np.ndarray, has_command: np.ndarray,
              external: np.ndarray | None = None, external_pos: np.ndarray | None = None,
              external_vel: np.ndarray | None = None) -> StepResult:
        """Move the bodies by external commands (the world process; reference path).

        commands: ``(B, N, D)`` velocity commands; has_command: ``(B, N)`` False = coast;
        external: ``(B, N)`` bodies whose pose comes from outside (hardware) with
        ``external_pos``/``external_vel`` ``(B, N, D)`` instead of integration.
        """
        # the grid twin of metrics_core.connectivity_stats (O(N k), equal: tests)
        linked = connectivity if self.compiled_medium else connectivity_stats
        goal = self._goal()
        b, n, d = self.B, self.N, self.D
        new_pos, new_vel = np.empty((b, n, d)), np.empty((b, n, d))
        inside, at_goal = np.empty((b, n), bool), np.empty((b, n), bool)
        dist_nbrs, lcc = np.empty((b, n), np.int32), np.empty(b, np.int64)
        if self.compiled_medium and (external is None or not external.any()):
            # the body half compiled (world.kernel.bodies): the same numbers, no (N, M)
            # distance matrix; external poses can jump past its obstacle lists
            hit = np.empty((b, n), bool)
            obstacles, segments, _forces, body = self._kernel_world
            body_step(self.pos, self.vel, goal, self.inside, self.seeds, self.tick,
                      (np.ascontiguousarray(commands, np.float64),
                       np.ascontiguousarray(has_command, np.bool_), self.body.friction),
                      obstacles, segments, body, new_pos, new_vel, inside, hit, at_goal)
            for e in range(b):
                dist_nbrs[e], lcc[e] = linked(self.pos[e], self.active[e], 1.5 * self.sc.R)
            return self._finish(new_pos, new_vel, inside, hit, at_goal, dist_nbrs, lcc)
        for e in range(b):
            new_pos[e], new_vel[e] = move(self.body, self.pos[e], self.vel[e], commands[e],
                                          has_command[e], int(self.seeds[e]), np.arange(n),
                                          self.tick)
            if external is not None and external[e].any():
                new_pos[e][external[e]] = external_pos[e][external[e]]
                new_vel[e][external[e]] = external_vel[e][external[e]]
            inside[e], at_goal[e] = contacts(self.body, new_pos[e], self.obstacles[e],
                                             self.radii[e], goal[e], self.walls[e],
                                             self.wall_half[e])
            dist_nbrs[e], lcc[e] = linked(self.pos[e], self.active[e], 1.5 * self.sc.R)
        hit = inside & ~self.inside
        return self._finish(new_pos, new_vel, inside, hit, at_goal, dist_nbrs, lcc)

    def _goal(self) -> np.ndarray:
        if self._goal_cache is None:
            self._goal_cache = self.goal_of_robots()
        return self._goal_cache

    def _finish(self, new_pos, new_vel, inside, hit, at_goal, dist_nbrs, lcc) -> StepResult:
        """Commit one step's results, apply the stage rules, report."""
        if np.count_nonzero(self.done):  # (a quarter of .any()'s cost on B bools)
            live = ~self.done
            new_pos[~live] = self.pos[~live]
            new_vel[~live] = self.vel[~live]
            inside = np.where(live[:, None], inside, self.inside)
            hit = hit & live[:, None]
            at_goal = np.where(live[:, None], at_goal, self.at_goal)
            self.stage_tick += live
        else:
            self.stage_tick += 1
        self._spare = (self.pos, self.vel)
        self.pos, self.vel = new_pos, new_vel
        # a copy: a stage's close clears the arrivals' at_goal for their next stage, and
        # the result reports this step's contacts as they were
        self.inside, self.hit, self.at_goal = inside, hit, at_goal.copy()
        self.damaged = self.damaged | inside
        # within the goal radius at some tick of the current stage: in the corridor the
        # robots that go on to the next stage (world.stages)
        self.ever_at_goal = self.ever_at_goal | at_goal
        self.tick += 1
        closed = stages.apply(self)
        if closed:
            self._goal_cache = None
            for e, *_ in closed:
                if not self.done[e]:  # a new stage opened: nobody has reached its goal yet
                    self.ever_at_goal[e] = False
        return StepResult(
            tick=self.tick, lcc=lcc, at_goal=at_goal, inside=inside, hit=hit,
            dist_nbrs=dist_nbrs, active=self.active.copy(), stage=self.stage.copy(),
            closed=closed, done=self.done.copy(),
        )

    @cached_property
    def _kernel_world(self) -> tuple:
        """The step's inputs that stay fixed for the engine's life, as plain tuples
        (``world.kernel.inputs``): the obstacles, the walls, the law and the body (read
        once: the scenario's are properties)."""
        sc = self.sc
        return plain(
            Obstacles(self.obstacles, self.radii, *self.ogrid, *self.ohood),
            Segments(self.walls, self.wall_half, *self.wgrid, *self.wgrid_near),
            Forces(self.cfg.law, self.cfg.formation == SQUARE, sc.R, self.cfg.goal_model),
            Body(sc.sensor_range, 1.5 * sc.R, sc.obstacles_occlusion, sc.obstacle_margin,
                 sc.obstacles_safety_zone, sc.robots_vmax, sc.robots_dt, sc.robots_mass,
                 sc.robots_radius, sc.goal_radius, sc.world_walls, self.body.wall_low,
                 self.body.wall_high, sc.noise_sensor, sc.noise_actuation),
        )

    def _kernel_step(self, goal):
        b, n, d = self.B, self.N, self.D
        if self._genomes is None:
            self._genomes = pad(self.rules())
            self._same_rules = same_rules(self._genomes)
        if self._spare is not None and self._spare[0].shape == (b, n, d):
            out_pos, out_vel = self._spare
        else:
            out_pos, out_vel = np.empty((b, n, d)), np.empty((b, n, d))
        out_inside = np.empty((b, n), bool)
        out_hit = np.empty((b, n), bool)
        out_at_goal = np.empty((b, n), bool)
        out_dist = np.empty((b, n), np.int32)
        out_lcc = np.empty(b, np.int64)
        self.vis_count = np.empty((b, n), np.int32)
        self.vis_ids = np.empty((b, n, self.visible_k), np.int64)
        if self._sight is None:  # line-of-sight certificates (world.kernel.sight)
            self._sight = self._new_sight()
        obstacles, segments, forces, body = self._kernel_world
        kernel, threads = self._step_kernel()
        before = numba.get_num_threads()
        if threads != before:
            numba.set_num_threads(threads)
        t0 = time.perf_counter()
        kernel(
            tuple(Swarm(self.pos, self.vel, self.active, goal, self._genomes, self._same_rules,
                        self.spin, self.inside, self.seeds, self.tick)),
            obstacles, segments, forces, body,
            *Outputs(out_pos, out_vel, out_inside, out_hit, out_at_goal, out_dist, out_lcc,
                     self.vis_count, self.vis_ids),
            tuple(Certificates(*self._sight, self.sight_cap)),
        )
        seconds = time.perf_counter() - t0
        if threads != before:
            numba.set_num_threads(before)
        if self._chooser is not None:
            self._chooser.record(seconds)
        return out_pos, out_vel, out_inside, out_hit, out_at_goal, out_dist, out_lcc

    def _step_kernel(self):
        """``(kernel, threads)`` for the next step. ``"fused"`` / ``"wide"``: that step on
        numba's threads. ``"auto"``: on one thread, or for one environment the wide step
        does not take (one thread's work), the fused step on one thread; else, when
        threads can share the work (several environments, or one of at least
        ``WIDE_MIN_ROBOTS`` robots without occlusion for the wide step), the fused step
        on one thread or that step on every thread, whichever ``world.kernel.choice``
        measures faster on these very steps, re-measured as the machine's load moves."""
        every = numba.get_num_threads()
        wide_ok = self.B == 1 and self.N >= WIDE_MIN_ROBOTS and not self.sc.obstacles_occlusion
        if self.kernel_step == "wide":
            return self._wide(), every
        if self.kernel_step == "fused" or every == 1 or self.N == 0:
            self._chooser = None
            return self._fused_step, every
        if self.B == 1 and not wide_ok:  # one environment is one thread's work anyway, and
            self._chooser = None  # the others would only wait at the region's barrier
            return self._fused_step, 1
        if self._chooser is None or self._chooser_threads != every:
            self._chooser, self._chooser_threads = StepChooser(), every
        if self._chooser.pick() == 0:
            return self._fused_step, 1
        return (self._wide() if wide_ok else self._fused_step), every

    def _wide(self):
        if self._wide_step is None:
            self._wide_step = wide_step_for(self._law)
        return self._wide_step

    def kernel_choice(self) -> dict | None:
        """What ``kernel_step="auto"`` measured and keeps (``world.kernel.choice``), or
        None when it has nothing to choose."""
        return None if self._chooser is None else self._chooser.state()

    def disable_sight_certificates(self) -> None:
        """Test every line of sight anew each step (``world.kernel.sight``; the same
        answers, slower: for benchmarks and tests of the certificates)."""
        self._certify = False
        self._sight = None
        self._vis_sight = None

    def visibility(self, e: int, rng: float) -> np.ndarray:
        """``(N, N)`` who perceives whom in environment ``e`` at range ``rng`` (units), at
        the current positions: ``world.kernel.visible.visibility`` with this engine's obstacle
        and wall grids (the world's perception and radio, and the online driver's)."""
        if not self.compiled_medium:
            one = np.s_[e:e + 1]
            return medium.robot_visibility(self.pos[one], rng, self.obstacles[one],
                                           self.radii[one], self.sc.obstacles_occlusion,
                                           self.walls[one], self.wall_half[one])[0]
        return visible.visibility(self.pos[e], self.scene(e), rng, self.sc.obstacles_occlusion,
                                  *(c[e] for c in self.visibility_sight()), self.sight_cap)

    def visible_lists(self, e: int, rng: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`visibility` as per-robot lists, ``(ids (N, K), counts (N,))``: robot i
        perceives ``ids[i, :counts[i]]`` (ascending, -1 beyond), found in a cell grid
        (``world.kernel.visible``; no ``(N, N)`` matrix, so 10,000 robots cost what
        their neighbours do)."""
        if not self.compiled_medium:
            return medium.lists_of(self.visibility(e, rng))
        return visible.visible_lists(self.pos[e], self.scene(e), rng,
                                     self.sc.obstacles_occlusion,
                                     *(c[e] for c in self.visibility_sight()), self.sight_cap)

    def scene(self, e: int | None = None) -> tuple:
        """What ``world.kernel.visible`` reads of the obstacles and walls: centres, radii
        and their grid, segments, half thicknesses and their grid (for lines of sight);
        of environment ``e``, or stacked ``(B, ...)`` when None."""
        parts = (self.obstacles, self.radii, *self.ogrid, self.walls, self.wall_half,
                 *self.wgrid)
        return parts if e is None else tuple(a[e] for a in parts)

    def visibility_sight(self):
        """The line-of-sight certificates of :meth:`visibility` (``world.kernel.sight``;
        kept apart from the step's: both hold at any positions, and apart neither
        overwrites the pairs the other tested last)."""
        if self._vis_sight is None:
            self._vis_sight = self._new_sight()
        return self._vis_sight

    def _new_sight(self):
        """Empty certificates, or disabled ones (no occlusion, too many pairs, or
        :meth:`disable_sight_certificates`)."""
        on = self._certify and self.sc.obstacles_occlusion and sight_cache_fits(self.B, self.N)
        return sight_cache(self.B, self.N, self.D, on)

    def perception(self, e: int, goal: np.ndarray | None = None):
        """The reference perception of environment ``e`` at the current tick."""
        sc = self.sc
        goal = self.goal_of_robots()[e] if goal is None else goal
        return perceive(
            self.pos[e], self.vel[e], goal, self.spin[e], self.obstacles[e], self.radii[e],
            sensor_range=sc.sensor_range, obstacle_margin=sc.obstacle_margin,
            occlusion=sc.obstacles_occlusion, noise=sc.noise_sensor, seed=int(self.seeds[e]),
            tick=self.tick, hit=self.hit[e], damaged=self.damaged[e], at_goal=self.at_goal[e],
            stage=self.stage[e], active=self.active[e], walls=self.walls[e],
            wall_half=self.wall_half[e],
        )
