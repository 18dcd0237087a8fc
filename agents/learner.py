"""The DAEDALUS learner (thesis Ch. 6-7): every robot's own rules, worthiness, mutation rate.

Part of the mind step: ``learn(state, perception, inbox, tick, cfg)`` runs before the
controller on N robots at once (N = 1 in an agent process, B x N stacked in the batch
engine) and returns the new state and an outbox (``agents.radio``). Every decision
uses only the robot's own perception and the messages the medium delivered: there is
no global observer.

Decisions (SPEC §5 DECIDE; every number is a :class:`LearnerConfig` field):

- *Worthiness* starts at 1000; entering an obstacle costs ``collision_cost`` (100), a
  tick spent stuck costs ``stuck_cost`` (1); credit (a switch) adds to it.
- *Stuck*: the robot's goal-directed speed ``v . g/|g|`` (own odometry and goal
  bearing), smoothed by an exponential moving average of weight ``smoothing`` (0.05,
  about 20 ticks), is below ``stuck_speed`` (0.25 units/tick) after at least
  ``patience`` (30) ticks since the stage began or the robot last changed its rules.
  Robots at the goal or left behind are never stuck. *Moving* (in the beacon) is the
  robot's own motion with no patience window: at the goal, or a smoothed goal-directed
  speed of at least ``stuck_speed``. "Not moving" is the predicate of being stuck
  without its wait, so a robot that stands still says so at once ("not moving (due to
  an obstacle)", thesis §7.4; "stuck ... (i.e. they make no progress towards the
  goal)", §6.5.1): a still group in range of each other has no moving neighbour, and
  its members panic; a still robot is never a neighbour to receive rules from.
- A *mutation at rate m* (``mutation = "per-allele"``, the default) reads Fig 4.2
  literally: each allele of the block gets N(0, ``allele_sigma`` x range) with
  probability Pm = m, then is clipped to the thesis bounds. ``mutation = "range"`` adds
  N(0, m x allele range) to every allele of the block (Pm = 1 within the block).
- A *rules event* is a change of the rules the robot acts by (``empty_events =
  "ignore"``, the default): a mutation that draws no allele, or only alleles the goal
  model ignores (under ``constant`` the goal block is ``fmax_g`` alone), or whose draw
  the bounds clip away, and a reply equal to the block the robot holds, change nothing:
  they neither bump the rules version nor restart the patience, so a stuck robot draws
  again on the next tick until its rules change ("rapidly mutate", thesis 1183). A
  request restarts nothing either. ``"restart"`` is the earlier reading: every
  selected mutation, every reply and every request restarts the patience.
- ``left_behind_cost`` (default 1, on: thesis 1140) penalises a robot that loses
  neighbours while it moves toward the goal; ``mutate_received`` (off) mutates received
  rules at the receiver's rate (docs/learning.md, docs/physics.md give the readings).
- Every active robot broadcasts a beacon each tick (worthiness, mutation rate, moving,
  rules version). Rules travel by request and reply: the learner sends ``req`` to the
  chosen neighbour, which answers ``rules`` the next tick, which arrives the tick after:
  an exchange takes two ticks and both hops must pass the medium (range and line of
  sight at the time). A request not answered within ``reply_timeout`` ticks lapses.
- Teacher choice: the neighbour with the highest worthiness (ties: lowest id).

Modes: ``copy_obstacle`` (Ch. 6, §6.4.2: copy a better neighbour's obstacle-robot block;
a collision with no better neighbour in range mutates the own block at the own rate),
``survival = "mutate"`` (Ch. 6, §6.5.1: stuck with neighbours mutates robot-robot at
``rr_rate`` 1%, alone panics robot-goal at ``panic_rate`` 5%), ``survival = "receive"``
(Ch. 7, §7.4: stuck with a moving neighbour receives its robot-robot block; with none
panics robot-goal at the robot's own mutation rate), ``extended`` (the mutation rate
travels with received rules, §7.6). Beyond the thesis (§9.3): ``warn``, ``credit``, ``gas``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import ClassVar

import numpy as np

from agents import laws, radio
from agents.law_registry import spec_for
from agents.learner_state import COUNTS, LearnerArrays  # noqa: F401  (COUNTS re-exported)
from agents.mutation import (  # noqa: F401  (the learner's operators, re-exported)
    BOUNDS,
    HETEROGENEOUS_RATES,
    MUTATION_READINGS,
    initial_rules,
    mutate_block,
    mutation_rates,
)

SURVIVAL = ("none", "mutate", "receive")
EMPTY_EVENTS = ("ignore", "restart")


@dataclass(frozen=True)
class LearnerConfig:
    """The DAEDALUS learner's settings, and the learner choice that names it: like
    ``agents.learner_registry.LearnerChoice`` it answers ``name`` ("daedalus") and
    ``settings`` (itself), so a ``MindConfig.learner`` has one shape whichever learner
    it names."""

    name: ClassVar[str] = "daedalus"
    copy_obstacle: bool = False
    survival: str = "none"
    extended: bool = False
    warn: bool = False
    credit: bool = False
    gas: bool = False
    collision_cost: float = 100.0
    stuck_cost: float = 1.0
    stuck_speed: float = 0.25
    smoothing: float = 0.05
    patience: int = 30  # chosen by the sweep rule of docs/physics.md
    rr_rate: float = 0.01
    panic_rate: float | None = 0.05  # None: the robot's own mutation rate (Ch. 7)
    reply_timeout: int = 3
    gas_ticks: int = 60
    gas_friction: float = 0.02
    credit_amount: float = 50.0
    credit_decay: float = 0.5
    warn_window: int = 200
    # Defaults by the rule of docs/physics.md: Fig 4.2 read literally, the
    # "left their neighbours behind" penalty on at the unit of stuck_cost.
    mutation: str = "per-allele"  # Pm = the rate per allele, N(0, allele_sigma x range)
    allele_sigma: float = 0.1  # the offline EA's sigma; "range": sigma = rate x range
    mutate_received: bool = False
    left_behind_cost: float = 1.0
    # a mutation or reply that leaves the acted-by rules as they were: "ignore" (not a
    # rules event: the text's "rapidly mutate", 1183) or "restart" (the patience anyway)
    empty_events: str = "ignore"
    # Fig 4.2's "boundary checking": "clip" (the offline EA's operator, docs/physics.md)
    # or "reflect" a draw past a bound back inside
    mutation_bounds: str = "clip"

    def __post_init__(self):
        if self.survival not in SURVIVAL:
            raise ValueError(f"survival must be one of {SURVIVAL}, got {self.survival!r}")
        if self.mutation_bounds not in BOUNDS:
            raise ValueError(f"mutation_bounds must be one of {BOUNDS}, "
                             f"got {self.mutation_bounds!r}")
        if self.empty_events not in EMPTY_EVENTS:
            raise ValueError(f"empty_events must be one of {EMPTY_EVENTS}, "
                             f"got {self.empty_events!r}")
        if self.mutation not in MUTATION_READINGS:
            raise ValueError(f"mutation must be one of {MUTATION_READINGS}, "
                             f"got {self.mutation!r}")
        for name in ("patience", "reply_timeout", "gas_ticks", "warn_window"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise ValueError(f"{name} must be an integer, got {v!r}")
        if not isinstance(self.mutate_received, bool):
            raise ValueError(f"mutate_received must be true or false, "
                             f"got {self.mutate_received!r}")
        if not (isinstance(self.allele_sigma, (int, float)) and 0.0 < self.allele_sigma <= 1.0):
            raise ValueError(f"allele_sigma must be in (0, 1] (a fraction of each allele's "
                             f"range), got {self.allele_sigma!r}")
        if not (isinstance(self.left_behind_cost, (int, float))
                and 0.0 <= self.left_behind_cost < float("inf")):
            raise ValueError(f"left_behind_cost must be a finite number >= 0, "
                             f"got {self.left_behind_cost!r}")
        if not 0.0 < self.smoothing <= 1.0:
            raise ValueError("smoothing must be in (0, 1]")
        if self.patience < 1 or self.reply_timeout < 1 or self.gas_ticks < 1:
            raise ValueError("patience, reply_timeout and gas_ticks must be >= 1")

    @property
    def settings(self) -> LearnerConfig:
        return self

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> LearnerConfig:
        if not isinstance(d, dict):
            raise ValueError("learner config must be a map")
        names = {f.name for f in fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ValueError(f"unknown learner settings {sorted(unknown)}")
        return cls(**d)


# ------------------------------------------------------------------ set-up
def init_learner(state, cfg):
    """Add the learner's per-robot arrays to a mind state (``LearnerArrays``)."""
    n = state.n
    block = spec_for(cfg.law).block
    state.learner = LearnerArrays.start(n, block, state.mutation_rate)
    return state


# ------------------------------------------------------------------ helpers
def _best_per_receiver(recv: np.ndarray, sender: np.ndarray, w: np.ndarray, n: int,
                       mask: np.ndarray | None = None, order: np.ndarray | None = None
                       ) -> np.ndarray:
    """Row index of the best message per receiver (highest w, then lowest sender), -1 if none.

    ``order``: the rows already ranked by :func:`_rank` (shared by several queries)."""
    best = np.full(n, -1, np.int64)
    if order is None:
        order = _rank(recv, sender, w)
    if mask is not None:
        order = order[mask[order]]
    if order.size == 0:
        return best
    r = recv[order]
    first = np.ones(order.size, bool)
    first[1:] = r[1:] != r[:-1]
    best[r[first]] = order[first]
    return best


def _rank(recv: np.ndarray, sender: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Rows by receiver, then worthiness (highest first), then sender id (lowest first)."""
    return np.lexsort((sender, -w, recv))


def _goal_speed(velocity: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """``v . g / |g|`` per robot, summed axis by axis in a fixed order."""
    dot = np.zeros(velocity.shape[0])
    gg = np.zeros(velocity.shape[0])
    for d in range(velocity.shape[1]):
        dot = dot + velocity[:, d] * goal[:, d]
        gg = gg + goal[:, d] * goal[:, d]
    dist = np.sqrt(gg)
    return np.where(dist > 0, dot / np.where(dist > 0, dist, 1.0), 0.0)


def _true_rules(state, block_rr: np.ndarray, fr: int) -> np.ndarray:
    """Rules as shared with others: the saved robot-robot block and friction in gas mode."""
    L = state.learner
    gas = L.gas_left > 0
    if not gas.any():
        return state.rules
    out = state.rules.copy()
    out[np.ix_(gas, block_rr)] = L.saved_rr[gas]
    out[gas, fr] = L.saved_fr[gas]
    return out


# ------------------------------------------------------------------ the step
class _Step:
    """One learning step's working state: the robots' new rules ``(N, G)``, worthiness,
    mutation rates and rules versions ``(N,)``, and what the phases of :func:`learn`
    decide for the later ones (every array ``(N,)`` unless noted)."""

    def __init__(self, state, p, inbox, tick: int, cfg):
        self.lc, self.law, self.tick, self.p = cfg.learner.settings, cfg.law, tick, p
        self.state = state
        self.spec = spec_for(cfg.law)
        self.genes = self.spec.size
        if inbox is None or isinstance(inbox, list):
            inbox = radio.inbox_from_messages(inbox, self.genes)
        self.inbox = inbox
        self.n, self.L = state.n, state.learner
        self.rules = state.rules.copy()
        self.w = state.worthiness.copy()
        self.mu = state.mutation_rate.copy()
        self.rv = state.rules_version.copy()
        self.changed = np.zeros(self.n, bool)
        self.active = p.active
        self.learning = p.active & ~p.at_goal
        self.rr_cols, self.or_cols, self.gr_cols = (self.spec.indices(b) for b in ("rr", "or",
                                                                                    "gr"))
        self.cols = {1: self.or_cols, 2: self.rr_cols, 3: self.gr_cols}
        # "restart": every mutation, reply and request restarts the patience (the
        # earlier reading); else only a change of the alleles the forces read
        self.restart = self.lc.empty_events == "restart"
        self.acted = laws.acted_alleles(self.genes, self.spec.block, cfg.goal_model)
        self.req_to = np.full(self.n, -1, np.int64)
        self.req_what = np.zeros(self.n, np.int64)
        self.mutate: dict[str, np.ndarray] = {}

    def seed(self, sel: np.ndarray):
        s = self.state.seed
        return s[sel] if np.ndim(s) else s


def learn(state, p, inbox, tick: int, cfg):
    """One learning step of N robots; returns ``(state, outbox)``. See the module doc.

    The phases, in order: the motion estimate, the replies to our requests, the robot's
    own experience, what its neighbours said, then what it does about it (requests,
    mutations, gas mode), the mechanisms beyond the thesis, and the outbox."""
    t = _Step(state, p, inbox, tick, cfg)
    _motion(t)
    _adopt_replies(t)
    _own_experience(t)
    _hear_neighbours(t)
    _survive(t)
    if t.lc.copy_obstacle:
        _copy_obstacle(t)
    _act(t)
    _beyond_the_thesis(t)
    t.rv = t.rv + t.changed
    t.L.prev_stage = p.stage.copy()
    t.L.prev_at_goal = p.at_goal.copy()
    state.rules, state.worthiness, state.mutation_rate, state.rules_version = (
        t.rules, t.w, t.mu, t.rv)
    return state, _outbox(t)


def _motion(t: _Step) -> None:
    """Stage start (or first tick): reset the motion estimate; then smooth it."""
    L, lc = t.L, t.lc
    t.fresh = t.p.stage != L.prev_stage
    L.ema = np.where(t.fresh, 0.0, L.ema)
    L.gas_used = L.gas_used & ~t.fresh  # one gas escape per stage
    L.age = np.where(t.fresh, 0, L.age + 1)
    t.gs = _goal_speed(t.p.velocity, t.p.goal)
    L.ema = (1.0 - lc.smoothing) * L.ema + lc.smoothing * t.gs


def _adopt_replies(t: _Step) -> None:
    """The replies to our requests: adopt the best matching one's block (and, extended,
    its mutation rate); requests unanswered for ``reply_timeout`` ticks lapse."""
    L, lc, spec, R = t.L, t.lc, t.spec, t.inbox["rules"]
    received = np.zeros(t.n, np.int64)  # the block received this tick (1 or, 2 rr, 3 gr)
    before = t.rules.copy() if R["recv"].size else None
    got = np.zeros(t.n, bool)  # a matching reply arrived
    if R["recv"].size:
        match = (L.pend_from[R["recv"]] == R["from"]) & (L.pend_what[R["recv"]] == R["what"])
        best = _best_per_receiver(R["recv"], R["from"], R["w"], t.n, match)
        got = best >= 0
        for i in np.nonzero(best >= 0)[0]:
            row = best[i]
            c = t.cols[int(R["what"][row])]
            block = np.clip(R["g"][row, c], spec.low[c], spec.high[c])
            L.pend_from[i] = -1
            L.teacher[i], L.teacher_rv[i] = R["from"][row], R["rv"][row]
            same = np.array_equal(block[t.acted[c]], t.rules[i, c][t.acted[c]])
            if same and not (t.restart or lc.mutate_received):
                continue  # the block it acts by already: no rules event (module doc)
            if L.gas_left[i] > 0 and int(R["what"][row]) == 2:
                L.gas_left[i] = 0  # the received robot-robot block ends gas mode
            t.rules[i, c] = block
            bad = lc.warn and R["mu"][row] == L.bad_mu[i] and t.tick <= L.bad_until[i]
            if lc.extended and not bad and R["mu"][row] != t.mu[i]:
                L.prev_mu[i], t.mu[i] = t.mu[i], R["mu"][row]
                L.adopted_tick[i] = t.tick
            received[i] = int(R["what"][row])
    if lc.mutate_received and received.any():
        # the received block mutated at the receiver's rate (after an extended adoption,
        # the rate it now carries): thesis lines 1134, 1256; its own key (extra 1)
        for what, block in ((1, "or"), (2, "rr"), (3, "gr")):
            sel = received == what
            if sel.any():
                t.rules[sel] = mutate_block(t.rules[sel], t.law, block, t.mu[sel], t.seed(sel),
                                            t.state.ids[sel], t.tick, 1, lc.mutation,
                                            lc.allele_sigma, lc.mutation_bounds)
    taken = received > 0
    event = taken.copy()
    if event.any():  # what it now acts by differs from what it held
        event &= (t.rules[:, t.acted] != before[:, t.acted]).any(axis=1)
    L.count("replies", got, event)
    if t.restart:
        event = taken
    t.changed |= event
    L.age[event] = 0
    lapsed = (L.pend_from >= 0) & (t.tick - L.pend_tick > lc.reply_timeout)
    L.pend_from = np.where(lapsed, -1, L.pend_from)


def _own_experience(t: _Step) -> None:
    """Collisions and ticks spent stuck cost worthiness."""
    L, lc = t.L, t.lc
    t.hit = t.p.hit & t.active
    t.w = t.w - lc.collision_cost * t.hit
    t.stuck = t.learning & (L.age >= lc.patience) & (L.ema < lc.stuck_speed)
    t.w = t.w - lc.stuck_cost * t.stuck
    L.stuck = t.stuck


def _hear_neighbours(t: _Step) -> None:
    """What the neighbours said (beacons sent last tick): who is in range, who was lost
    on the way to the goal, the best neighbour and the best moving one."""
    L, lc, B = t.L, t.lc, t.inbox["beacon"]
    t.nbrs = (np.bincount(B["recv"], minlength=t.n)[:t.n] if B["recv"].size
              else np.zeros(t.n, np.int64))
    if lc.left_behind_cost > 0.0:
        # neighbours heard last tick and not this tick, while the robot moved toward the
        # goal (its goal-directed speed at the previous tick > 0): docs/learning.md
        lost = np.where((L.prev_nbrs >= 0) & ~t.fresh & t.learning & (L.prev_gs > 0.0),
                        np.maximum(L.prev_nbrs - t.nbrs, 0), 0)
        t.w = t.w - lc.left_behind_cost * lost
    L.prev_nbrs = t.nbrs
    L.prev_gs = t.gs
    ranked = _rank(B["recv"], B["from"], B["w"])
    t.best_any = _best_per_receiver(B["recv"], B["from"], B["w"], t.n, order=ranked)
    t.best_mv = _best_per_receiver(B["recv"], B["from"], B["w"], t.n, B["mv"], order=ranked)
    t.free = t.learning & (L.pend_from < 0)


def _survive(t: _Step) -> None:
    """A stuck robot's survival rule: receive a moving neighbour's robot-robot block or
    panic (Ch. 7), or mutate robot-robot / robot-goal (Ch. 6); gas mode beyond."""
    L, lc, B, stuck, free = t.L, t.lc, t.inbox["beacon"], t.stuck, t.free
    if lc.survival == "receive":
        ask = free & stuck & (t.best_mv >= 0)
        t.req_to = np.where(ask, B["from"][np.maximum(t.best_mv, 0)] if B["from"].size else -1,
                            t.req_to)
        t.req_what = np.where(ask, 2, t.req_what)
        alone = free & stuck & (t.best_mv < 0)
        if lc.gas:
            start_gas = alone & (L.gas_left == 0) & ~L.gas_used
            L.gas_used = L.gas_used | start_gas
            if start_gas.any():
                L.saved_rr[start_gas] = t.rules[np.ix_(start_gas, t.rr_cols)]
                L.saved_fr[start_gas] = t.rules[start_gas, t.spec.friction_index]
                t.rules[start_gas] = gas_rules(t.rules[start_gas], t.law, lc.gas_friction)
                L.gas_left[start_gas] = lc.gas_ticks
                L.age[start_gas] = 0
            alone = alone & ~start_gas & (L.gas_left == 0)
        t.mutate["gr"] = alone
    elif lc.survival == "mutate":
        t.mutate["rr"] = free & stuck & (t.nbrs > 0)
        t.mutate["gr"] = free & stuck & (t.nbrs == 0)


def _copy_obstacle(t: _Step) -> None:
    """Ch. 6: ask a better neighbour for its obstacle-robot block; a collision with none
    in range mutates the own block."""
    L, B = t.L, t.inbox["beacon"]
    has = t.best_any >= 0
    safe = np.maximum(t.best_any, 0)
    bw = np.where(has, B["w"][safe] if B["w"].size else 0.0, -np.inf)
    bid = np.where(has, B["from"][safe] if B["from"].size else -1, -1)
    brv = np.where(has, B["rv"][safe] if B["rv"].size else -1, -1)
    new_teacher = (bid != L.teacher) | (brv != L.teacher_rv)
    ask = t.free & (t.req_to < 0) & has & (bw > t.w) & new_teacher
    t.req_to = np.where(ask, bid, t.req_to)
    t.req_what = np.where(ask, 1, t.req_what)
    t.mutate["or"] = t.hit & t.learning & ~(has & (bw > t.w)) & ~ask


def _act(t: _Step) -> None:
    """Apply the mutations, send the requests, and end gas mode that ran out (the saved
    robot-robot block comes back)."""
    L, lc = t.L, t.lc
    for block, sel in t.mutate.items():
        if not sel.any():
            continue
        rate = t.mu[sel] if block == "or" or (block == "gr" and lc.panic_rate is None) else (
            lc.rr_rate if block == "rr" else lc.panic_rate)
        old = t.rules[sel]
        new = mutate_block(old, t.law, block, rate, t.seed(sel), t.state.ids[sel], t.tick, 0,
                           lc.mutation, lc.allele_sigma, lc.mutation_bounds)
        event = sel.copy()
        if not t.restart:  # a draw on an ignored allele is empty; so is a clipped one
            new[:, ~t.acted] = old[:, ~t.acted]
        event[sel] = (new[:, t.acted] != old[:, t.acted]).any(axis=1)
        L.count(f"drawn_{block}", sel, event)
        if t.restart:
            event = sel
        t.rules[sel] = new
        t.changed |= event
        if block != "or":
            L.age[event] = 0
    t.asking = t.req_to >= 0
    L.pend_from = np.where(t.asking, t.req_to, L.pend_from)
    L.pend_what = np.where(t.asking, t.req_what, L.pend_what)
    L.pend_tick = np.where(t.asking, t.tick, L.pend_tick)
    if t.restart:
        L.age = np.where(t.asking, 0, L.age)
    gas = L.gas_left > 0
    L.gas_left = np.where(gas, L.gas_left - 1, 0)
    ending = gas & (L.gas_left == 0)
    if ending.any():
        t.rules[np.ix_(ending, t.rr_cols)] = L.saved_rr[ending]
        t.rules[ending, t.spec.friction_index] = L.saved_fr[ending]


def _beyond_the_thesis(t: _Step) -> None:
    """Credit trickles back to teachers; warnings about mutation rates (§9.3)."""
    L, lc, n, tick = t.L, t.lc, t.n, t.tick
    C = t.inbox["credit"]
    t.credit_to, t.credit_amt = np.full(n, -1, np.int64), np.zeros(n)
    if lc.credit:
        got = np.zeros(n)
        if C["recv"].size:
            np.add.at(got, C["recv"], C["amt"])
        t.w = t.w + got
        arrived = t.p.at_goal & ~L.prev_at_goal & t.active & (L.teacher >= 0)
        fwd = (got * lc.credit_decay >= 1.0) & (L.teacher >= 0)
        t.credit_amt = (np.where(arrived, lc.credit_amount, 0.0)
                        + np.where(fwd, got * lc.credit_decay, 0))
        t.credit_to = np.where(t.credit_amt > 0, L.teacher, -1)
    t.warn_out = np.zeros(n, bool)
    t.warn_mu = t.mu.copy()
    if lc.warn:
        Wn = t.inbox["warn"]
        if Wn["recv"].size:
            L.bad_mu[Wn["recv"]] = Wn["mu"]
            L.bad_until[Wn["recv"]] = tick + lc.warn_window
        regret = (t.stuck & (L.adopted_tick >= 0)
                  & (tick - L.adopted_tick <= lc.warn_window))
        t.warn_out = regret
        t.warn_mu = np.where(regret, t.mu, t.warn_mu)
        t.mu = np.where(regret, L.prev_mu, t.mu)
        L.bad_mu = np.where(regret, t.warn_mu, L.bad_mu)
        L.bad_until = np.where(regret, tick + lc.warn_window, L.bad_until)
        L.adopted_tick = np.where(regret, -1, L.adopted_tick)


def _outbox(t: _Step) -> dict:
    """Beacons, requests, replies to the requests we received, warnings, credit."""
    L, lc, active, genes = t.L, t.lc, t.active, t.genes
    w, mu, rv = t.w, t.mu, t.rv
    shared = _true_rules(t.state, t.rr_cols, t.spec.friction_index)
    # the robot's own motion, not "not stuck": stuck waits for the patience window,
    # which restarts at every rules event, so a still robot would say "moving" for
    # patience ticks after each one (module doc)
    moving = active & (t.p.at_goal | (L.ema >= lc.stuck_speed))
    out = {}
    a = np.nonzero(active)[0]
    out["beacon"] = radio.outbox_rows("beacon", a, -1, genes, w=w[a], mu=mu[a], mv=moving[a],
                                      rv=rv[a])
    q = np.nonzero(t.asking)[0]
    out["req"] = radio.outbox_rows("req", q, t.req_to[q], genes, what=t.req_what[q])
    Q = t.inbox["req"]
    ok = active[Q["recv"]] if Q["recv"].size else np.zeros(0, bool)
    s = Q["recv"][ok]
    out["rules"] = radio.outbox_rows("rules", s, Q["from"][ok], genes, what=Q["what"][ok],
                                     g=shared[s].reshape(-1, genes), mu=mu[s], w=w[s], rv=rv[s])
    wo = np.nonzero(t.warn_out & active)[0]
    out["warn"] = radio.outbox_rows("warn", wo, -1, genes, mu=t.warn_mu[wo])
    co = np.nonzero(t.credit_to >= 0)[0]
    out["credit"] = radio.outbox_rows("credit", co, t.credit_to[co], genes,
                                      amt=t.credit_amt[co], rv=L.teacher_rv[co])
    return out


def gas_rules(rules: np.ndarray, law: int, friction: float = 0.02) -> np.ndarray:
    """A gas-like law (beyond the thesis, §9.3): no cohesion, little damping.

    In physicomimetics the phase is set by the law: a solid binds, a liquid flows, a
    gas neither binds nor settles. LJ: c at its lower and d at its upper bound put the
    equilibrium at R (2d/c)^(1/6) = 1.65 R, beyond the 1.5 R sensing range, so every
    sensed neighbour repels; Newtonian: G at its lower bound. Friction drops to
    ``friction``, so the robot keeps the energy the goal force gives it and bounces
    off obstacles instead of settling in the trap's equilibrium.
    """
    spec = spec_for(law)
    out = rules.copy()
    out[:, spec.friction_index] = max(spec.low[spec.friction_index], friction)
    cols = spec.indices("rr")
    if spec.block == 4:
        out[:, cols[1]] = spec.low[cols[1]]
        out[:, cols[2]] = spec.high[cols[2]]
    else:
        out[:, cols[0]] = spec.low[cols[0]]
    return out


def outbox_to_messages(outbox) -> list[dict]:
    """Message maps for an agent's ``ActionMsg.outbox`` (see ``agents.radio``)."""
    return radio.outbox_to_messages(outbox)

