"""Online (DAEDALUS) runs on the batch engine: B environments of learning robots.

The learner runs on all B x N robots at once as one stacked mind state (robot ids
0..N-1 within each environment, each robot keyed by its environment's seed), then
the compiled kernel moves the bodies with the updated rules, then the outboxes are
routed through the medium with the same visibility function the world process uses
(``world.kernel.visible.visibility`` at the radio range, at the positions the tick started
from). This is the distributed tick (docs/distributed.md) without the processes, so a
batch run and a distributed run of the same seed agree (tests/integration).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agents import radio
from agents.learner import LearnerConfig, initial_rules, mutation_rates
from agents.learner_registry import BUILTIN, LearnerChoice, init_learner, learn, name_of
from agents.mind import MindState
from agents.perception import Perception
from world.engine import BatchEngine, StepResult, mind_config
from world.kernel import visible
from world.scenario import Scenario


@dataclass
class OnlineSetup:
    """How the robots start: ``base`` rules ``(G,)`` mutated at ``init_rate`` per robot,
    and the mutation-rate ``scheme`` (a rate, or "heterogeneous"). ``learner``: what
    ``MindConfig.learner`` holds (``agents.learner_registry.learner_config(name,
    settings)``), None for fixed rules."""

    base: np.ndarray
    learner: LearnerConfig | LearnerChoice | None
    scheme: float | str = 0.05
    init_rate: float = 0.01


def start_rules(sc: Scenario, setup: OnlineSetup, env_seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``(rules (N, G), mutation rates (N,))`` of one environment; the world uses the same."""
    cfg = mind_config(sc)
    n = sc.robots_count
    lc = setup.learner
    if lc is None or name_of(lc) != BUILTIN or lc.settings.mutation == "range":  # today's
        rules = initial_rules(setup.base, cfg.law, env_seed, n, setup.init_rate)
    else:  # the initial copy mutated by the same reading (thesis line 1152, Fig 4.2)
        lc = lc.settings
        rules = initial_rules(setup.base, cfg.law, env_seed, n, setup.init_rate, lc.mutation,
                              lc.allele_sigma)
    return rules, mutation_rates(n, setup.scheme)


class OnlineEngine:
    """B corridor environments with (or without) a learner: DAEDALUS, or the one
    ``setup.learner`` names (``agents.learner_registry``)."""

    def __init__(self, sc: Scenario, seeds, setup: OnlineSetup):
        self.sc = sc
        starts = [start_rules(sc, setup, int(s)) for s in seeds]
        rules = np.stack([r for r, _ in starts])  # (B, N, G)
        self.eng = BatchEngine(sc, seeds, rules)
        self.cfg = mind_config(sc, setup.learner)
        b, n = self.eng.B, self.eng.N
        self.B, self.N = b, n
        self.state = MindState(
            ids=np.tile(np.arange(n, dtype=np.int64), b),
            seed=np.repeat(self.eng.seeds, n),
            rules=rules.reshape(b * n, -1).copy(),
            spin=self.eng.spin.reshape(-1).astype(np.int8),
            worthiness=np.full(b * n, 1000.0),
            mutation_rate=np.concatenate([m for _, m in starts]),
            rules_version=np.zeros(b * n, np.int64),
        )
        self.learning = setup.learner is not None
        if self.learning:
            self.state = init_learner(self.state, self.cfg)
        self.inbox = radio.empty_inbox(self.state.rules.shape[1])
        self.exchanges = 0

    def _inputs(self) -> Perception:
        """What the learner reads of each robot's perception (tick start), stacked."""
        e = self.eng
        goal = e.goal_of_robots()
        b, n, d = e.B, e.N, e.D
        none = np.zeros((b * n, 0), np.int64)
        return Perception(
            velocity=e.vel.reshape(b * n, d).copy(), goal=(goal - e.pos).reshape(b * n, d),
            robot_rel=np.zeros((b * n, 0, d)), robot_id=none, robot_spin=none.astype(np.int8),
            obstacle_rel=np.zeros((b * n, 0, d)), obstacle_radius=np.zeros((b * n, 0)),
            hit=e.hit.reshape(-1).copy(), damaged=e.damaged.reshape(-1).copy(),
            at_goal=e.at_goal.reshape(-1).copy(), stage=e.stage.reshape(-1).copy(),
            active=e.active.reshape(-1).copy(),
        )

    def _radio(self) -> np.ndarray:
        """``(B, N, N)`` radio visibility at the current positions (as the world does)."""
        e, sc = self.eng, self.sc
        return visible.visibility_batch(e.pos, e.scene(), sc.radio_range,
                                        sc.obstacles_occlusion, ~e.done,
                                        *e.visibility_sight(), e.sight_cap)

    @property
    def done(self) -> np.ndarray:
        return self.eng.done

    def step(self) -> StepResult:
        e = self.eng
        if self.learning:
            live = np.repeat(~e.done, self.N)
            before = self.state.rules
            self.state, outbox = learn(self.state, self._inputs(), self.inbox, e.tick, self.cfg)
            if not np.array_equal(before, self.state.rules):
                rules = self.state.rules.reshape(self.B, self.N, -1)
                for k in range(self.B):
                    e.minds[k].rules = rules[k]
                e.rules_changed()
            visible = self._radio()
            # Finished environments stay silent.
            for kind in outbox:
                keep = live[outbox[kind]["send"]]
                outbox[kind] = {f: v[keep] for f, v in outbox[kind].items()}
            res = e.step()
            self.inbox = radio.route_stacked(outbox, visible)
            self.exchanges += int(self.inbox["rules"]["recv"].size)
            return res
        return e.step()

    # ---------------------------------------------------------------- views
    def mutation_rates(self) -> np.ndarray:
        return self.state.mutation_rate.reshape(self.B, self.N)

    def initial_rates(self) -> np.ndarray:
        initial = getattr(self.state.learner, "initial_mu", None) if self.learning else None
        if initial is not None:  # DAEDALUS keeps the rates it started from
            return initial.reshape(self.B, self.N)
        return self.mutation_rates()
