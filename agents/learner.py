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

import numpy as np

from agents import radio, rng
from agents.law_registry import spec_for

SURVIVAL = ("none", "mutate", "receive")
MUTATION_READINGS = ("range", "per-allele")
HETEROGENEOUS_RATES = (0.01, 0.03, 0.05, 0.07, 0.09)
_MUT_EXTRA = {"or": 1, "rr": 2, "gr": 3, "init": 0}


@dataclass(frozen=True)
class LearnerConfig:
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

    def __post_init__(self):
        if self.survival not in SURVIVAL:
            raise ValueError(f"survival must be one of {SURVIVAL}, got {self.survival!r}")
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
def mutate_block(rules: np.ndarray, law: int, block: str, rate, seed, ids, tick: int,
                 extra: int = 0, reading: str = "range", allele_sigma: float = 0.1
                 ) -> np.ndarray:
    """Rules ``(K, G)`` with ``block`` ("or", "rr", "gr" or "all") mutated at ``rate``
    (``(K,)`` or scalar), keyed by (seed, id, tick).

    reading "range": every allele of the block gets N(0, rate x its range);
    "per-allele" (Fig 4.2): each allele, with probability ``rate``, gets
    N(0, allele_sigma x its range). Then the thesis bounds clip."""
    spec = spec_for(law)
    cols = np.arange(spec.size) if block == "all" else spec.indices(block)
    key_extra = _MUT_EXTRA.get(block, 0) + 8 * extra
    z = rng.normal(seed, ids, tick, rng.PURPOSE["mutation"], spec.size, extra=key_extra)
    rate = np.asarray(rate, np.float64).reshape(-1, 1)
    if reading == "per-allele":
        # the allele draws: extras 4..7 (+ 8 k), never the normals' 0..3 (+ 8 k)
        u = rng.uniform(seed, ids, tick, rng.PURPOSE["mutation"], spec.size,
                        extra=key_extra + 4)
        step = np.where(u < rate, z * (allele_sigma * (spec.high - spec.low)), 0.0)
    elif reading == "range":
        step = z * (rate * (spec.high - spec.low))
    else:
        raise ValueError(f"mutation reading must be one of {MUTATION_READINGS}, got {reading!r}")
    out = rules.copy()
    out[:, cols] = np.clip(rules[:, cols] + step[:, cols], spec.low[cols], spec.high[cols])
    return out


def initial_rules(base: np.ndarray, law: int, seed: int, n: int, rate: float = 0.01,
                  reading: str = "range", allele_sigma: float = 0.1) -> np.ndarray:
    """Each robot's starting rules ``(N, G)``: the base law mutated at ``rate`` (§6.4.1),
    under the mutation ``reading`` of :func:`mutate_block`."""
    rules = np.broadcast_to(np.asarray(base, np.float64), (n, base.size)).copy()
    if rate <= 0:
        return rules
    spec = spec_for(law)
    z = rng.normal(seed, np.arange(n), 0, rng.PURPOSE["init_rules"], spec.size)
    if reading == "per-allele":
        u = rng.uniform(seed, np.arange(n), 0, rng.PURPOSE["init_rules"], spec.size, extra=1)
        step = np.where(u < rate, z * (allele_sigma * (spec.high - spec.low)), 0.0)
        return np.clip(rules + step, spec.low, spec.high)
    if reading != "range":
        raise ValueError(f"mutation reading must be one of {MUTATION_READINGS}, got {reading!r}")
    return np.clip(rules + z * (rate * (spec.high - spec.low)), spec.low, spec.high)


def mutation_rates(n: int, scheme: str | float) -> np.ndarray:
    """``(N,)`` rates: a number (homogeneous) or "heterogeneous" (five equal groups)."""
    if isinstance(scheme, str):
        if scheme != "heterogeneous":
            raise ValueError(f"mutation scheme must be a rate or 'heterogeneous', got {scheme!r}")
        groups = (np.arange(n) * len(HETEROGENEOUS_RATES)) // n
        return np.array(HETEROGENEOUS_RATES)[groups]
    return np.full(n, float(scheme))


def init_learner(state, cfg):
    """Add the learner's per-robot arrays to a mind state (all shapes ``(N,)``)."""
    n = state.n
    block = spec_for(cfg.law).block
    state.learner = {
        "ema": np.zeros(n), "age": np.zeros(n, np.int64), "stuck": np.zeros(n, bool),
        "prev_stage": np.full(n, -1, np.int64), "prev_at_goal": np.zeros(n, bool),
        "pend_from": np.full(n, -1, np.int64), "pend_what": np.zeros(n, np.int64),
        "pend_tick": np.zeros(n, np.int64), "teacher": np.full(n, -1, np.int64),
        "teacher_rv": np.full(n, -1, np.int64), "gas_left": np.zeros(n, np.int64),
        "saved_rr": np.zeros((n, block)), "saved_fr": np.zeros(n), "gas_used": np.zeros(n, bool),
        "adopted_tick": np.full(n, -1, np.int64),
        "prev_mu": state.mutation_rate.copy(), "bad_mu": np.full(n, -1.0),
        "bad_until": np.full(n, -1, np.int64), "initial_mu": state.mutation_rate.copy(),
        "prev_nbrs": np.full(n, -1, np.int64), "prev_gs": np.zeros(n),
    }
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
    gas = L["gas_left"] > 0
    if not gas.any():
        return state.rules
    out = state.rules.copy()
    out[np.ix_(gas, block_rr)] = L["saved_rr"][gas]
    out[gas, fr] = L["saved_fr"][gas]
    return out


# ------------------------------------------------------------------ the step
def learn(state, p, inbox, tick: int, cfg):
    """One learning step of N robots; returns ``(state, outbox)``. See the module doc."""
    lc = cfg.learner
    spec = spec_for(cfg.law)
    genes = spec.size
    if inbox is None or isinstance(inbox, list):
        inbox = radio.inbox_from_messages(inbox, genes)
    n = state.n
    L = state.learner
    rules = state.rules.copy()
    w = state.worthiness.copy()
    mu = state.mutation_rate.copy()
    rv = state.rules_version.copy()
    changed = np.zeros(n, bool)
    active = p.active
    learning = active & ~p.at_goal

    # Stage start (or first tick): reset the motion estimate.
    fresh = p.stage != L["prev_stage"]
    L["ema"] = np.where(fresh, 0.0, L["ema"])
    L["gas_used"] = L["gas_used"] & ~fresh  # one gas escape per stage
    L["age"] = np.where(fresh, 0, L["age"] + 1)
    gs = _goal_speed(p.velocity, p.goal)
    L["ema"] = (1.0 - lc.smoothing) * L["ema"] + lc.smoothing * gs

    # Replies to our requests.
    rr_cols, or_cols, gr_cols = spec.indices("rr"), spec.indices("or"), spec.indices("gr")
    cols = {1: or_cols, 2: rr_cols, 3: gr_cols}
    R = inbox["rules"]
    received = np.zeros(n, np.int64)  # the block received this tick (1 or, 2 rr, 3 gr)
    if R["recv"].size:
        match = (L["pend_from"][R["recv"]] == R["from"]) & (L["pend_what"][R["recv"]] == R["what"])
        best = _best_per_receiver(R["recv"], R["from"], R["w"], n, match)
        for i in np.nonzero(best >= 0)[0]:
            row = best[i]
            c = cols[int(R["what"][row])]
            if L["gas_left"][i] > 0 and int(R["what"][row]) == 2:
                L["gas_left"][i] = 0  # the received robot-robot block ends gas mode
            rules[i, c] = np.clip(R["g"][row, c], spec.low[c], spec.high[c])
            changed[i] = True
            L["teacher"][i], L["teacher_rv"][i] = R["from"][row], R["rv"][row]
            bad = lc.warn and R["mu"][row] == L["bad_mu"][i] and tick <= L["bad_until"][i]
            if lc.extended and not bad and R["mu"][row] != mu[i]:
                L["prev_mu"][i], mu[i] = mu[i], R["mu"][row]
                L["adopted_tick"][i] = tick
            L["pend_from"][i] = -1
            L["age"][i] = 0
            received[i] = int(R["what"][row])
    if lc.mutate_received and received.any():
        # the received block mutated at the receiver's rate (after an extended adoption,
        # the rate it now carries): thesis lines 1134, 1256; its own key (extra 1)
        for what, block in ((1, "or"), (2, "rr"), (3, "gr")):
            sel = received == what
            if sel.any():
                seed = state.seed[sel] if np.ndim(state.seed) else state.seed
                rules[sel] = mutate_block(rules[sel], cfg.law, block, mu[sel], seed,
                                          state.ids[sel], tick, 1, lc.mutation,
                                          lc.allele_sigma)
    lapsed = (L["pend_from"] >= 0) & (tick - L["pend_tick"] > lc.reply_timeout)
    L["pend_from"] = np.where(lapsed, -1, L["pend_from"])

    # Own experience.
    hit = p.hit & active
    w = w - lc.collision_cost * hit
    stuck = learning & (L["age"] >= lc.patience) & (L["ema"] < lc.stuck_speed)
    w = w - lc.stuck_cost * stuck
    L["stuck"] = stuck

    # What the neighbours said (beacons sent last tick).
    B = inbox["beacon"]
    nbrs = np.bincount(B["recv"], minlength=n)[:n] if B["recv"].size else np.zeros(n, np.int64)
    if lc.left_behind_cost > 0.0:
        # neighbours heard last tick and not this tick, while the robot moved toward the
        # goal (its goal-directed speed at the previous tick > 0): docs/learning.md
        lost = np.where((L["prev_nbrs"] >= 0) & ~fresh & learning & (L["prev_gs"] > 0.0),
                        np.maximum(L["prev_nbrs"] - nbrs, 0), 0)
        w = w - lc.left_behind_cost * lost
    L["prev_nbrs"] = nbrs
    L["prev_gs"] = gs
    ranked = _rank(B["recv"], B["from"], B["w"])
    best_any = _best_per_receiver(B["recv"], B["from"], B["w"], n, order=ranked)
    best_mv = _best_per_receiver(B["recv"], B["from"], B["w"], n, B["mv"], order=ranked)
    free = learning & (L["pend_from"] < 0)
    req_to = np.full(n, -1, np.int64)
    req_what = np.zeros(n, np.int64)
    mutate: dict[str, np.ndarray] = {}

    if lc.survival == "receive":
        ask = free & stuck & (best_mv >= 0)
        req_to = np.where(ask, B["from"][np.maximum(best_mv, 0)] if B["from"].size else -1, req_to)
        req_what = np.where(ask, 2, req_what)
        alone = free & stuck & (best_mv < 0)
        if lc.gas:
            start_gas = alone & (L["gas_left"] == 0) & ~L["gas_used"]
            L["gas_used"] = L["gas_used"] | start_gas
            if start_gas.any():
                L["saved_rr"][start_gas] = rules[np.ix_(start_gas, rr_cols)]
                L["saved_fr"][start_gas] = rules[start_gas, spec.friction_index]
                rules[start_gas] = gas_rules(rules[start_gas], cfg.law, lc.gas_friction)
                L["gas_left"][start_gas] = lc.gas_ticks
                L["age"][start_gas] = 0
            alone = alone & ~start_gas & (L["gas_left"] == 0)
        mutate["gr"] = alone
    elif lc.survival == "mutate":
        mutate["rr"] = free & stuck & (nbrs > 0)
        mutate["gr"] = free & stuck & (nbrs == 0)

    if lc.copy_obstacle:
        has = best_any >= 0
        safe = np.maximum(best_any, 0)
        bw = np.where(has, B["w"][safe] if B["w"].size else 0.0, -np.inf)
        bid = np.where(has, B["from"][safe] if B["from"].size else -1, -1)
        brv = np.where(has, B["rv"][safe] if B["rv"].size else -1, -1)
        new_teacher = (bid != L["teacher"]) | (brv != L["teacher_rv"])
        ask = free & (req_to < 0) & has & (bw > w) & new_teacher
        req_to = np.where(ask, bid, req_to)
        req_what = np.where(ask, 1, req_what)
        mutate["or"] = hit & learning & ~(has & (bw > w)) & ~ask

    for block, sel in mutate.items():
        if not sel.any():
            continue
        rate = mu[sel] if block == "or" or (block == "gr" and lc.panic_rate is None) else (
            lc.rr_rate if block == "rr" else lc.panic_rate)
        seed = state.seed[sel] if np.ndim(state.seed) else state.seed
        rules[sel] = mutate_block(rules[sel], cfg.law, block, rate, seed, state.ids[sel], tick,
                                  0, lc.mutation, lc.allele_sigma)
        changed |= sel
        if block != "or":
            L["age"][sel] = 0

    asking = req_to >= 0
    L["pend_from"] = np.where(asking, req_to, L["pend_from"])
    L["pend_what"] = np.where(asking, req_what, L["pend_what"])
    L["pend_tick"] = np.where(asking, tick, L["pend_tick"])
    L["age"] = np.where(asking, 0, L["age"])

    # Gas mode runs out: the saved robot-robot block comes back.
    gas = L["gas_left"] > 0
    L["gas_left"] = np.where(gas, L["gas_left"] - 1, 0)
    ending = gas & (L["gas_left"] == 0)
    if ending.any():
        rules[np.ix_(ending, rr_cols)] = L["saved_rr"][ending]
        rules[ending, spec.friction_index] = L["saved_fr"][ending]

    # Beyond the thesis: credit trickles back to teachers; warnings about mutation rates.
    C = inbox["credit"]
    credit_to, credit_amt = np.full(n, -1, np.int64), np.zeros(n)
    if lc.credit:
        got = np.zeros(n)
        if C["recv"].size:
            np.add.at(got, C["recv"], C["amt"])
        w = w + got
        arrived = p.at_goal & ~L["prev_at_goal"] & active & (L["teacher"] >= 0)
        fwd = (got * lc.credit_decay >= 1.0) & (L["teacher"] >= 0)
        credit_amt = (np.where(arrived, lc.credit_amount, 0.0)
                      + np.where(fwd, got * lc.credit_decay, 0))
        credit_to = np.where(credit_amt > 0, L["teacher"], -1)
    warn_out = np.zeros(n, bool)
    warn_mu = mu.copy()
    if lc.warn:
        Wn = inbox["warn"]
        if Wn["recv"].size:
            L["bad_mu"][Wn["recv"]] = Wn["mu"]
            L["bad_until"][Wn["recv"]] = tick + lc.warn_window
        regret = stuck & (L["adopted_tick"] >= 0) & (tick - L["adopted_tick"] <= lc.warn_window)
        warn_out = regret
        warn_mu = np.where(regret, mu, warn_mu)
        mu = np.where(regret, L["prev_mu"], mu)
        L["bad_mu"] = np.where(regret, warn_mu, L["bad_mu"])
        L["bad_until"] = np.where(regret, tick + lc.warn_window, L["bad_until"])
        L["adopted_tick"] = np.where(regret, -1, L["adopted_tick"])

    rv = rv + changed
    L["prev_stage"] = p.stage.copy()
    L["prev_at_goal"] = p.at_goal.copy()
    state.rules, state.worthiness, state.mutation_rate, state.rules_version = rules, w, mu, rv

    # Outbox: beacons, requests, replies to the requests we received, warnings, credit.
    shared = _true_rules(state, rr_cols, spec.friction_index)
    # the robot's own motion, not "not stuck": stuck waits for the patience window,
    # which restarts at every rules event, so a still robot would say "moving" for
    # patience ticks after each one (module doc)
    moving = active & (p.at_goal | (L["ema"] >= lc.stuck_speed))
    out = {}
    a = np.nonzero(active)[0]
    out["beacon"] = radio.outbox_rows("beacon", a, -1, genes, w=w[a], mu=mu[a], mv=moving[a],
                                      rv=rv[a])
    q = np.nonzero(asking)[0]
    out["req"] = radio.outbox_rows("req", q, req_to[q], genes, what=req_what[q])
    Q = inbox["req"]
    ok = active[Q["recv"]] if Q["recv"].size else np.zeros(0, bool)
    s = Q["recv"][ok]
    out["rules"] = radio.outbox_rows("rules", s, Q["from"][ok], genes, what=Q["what"][ok],
                                     g=shared[s].reshape(-1, genes), mu=mu[s], w=w[s], rv=rv[s])
    wo = np.nonzero(warn_out & active)[0]
    out["warn"] = radio.outbox_rows("warn", wo, -1, genes, mu=warn_mu[wo])
    co = np.nonzero(credit_to >= 0)[0]
    out["credit"] = radio.outbox_rows("credit", co, credit_to[co], genes, amt=credit_amt[co],
                                      rv=L["teacher_rv"][co])
    return state, out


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

