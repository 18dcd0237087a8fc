"""The learner conformance test, shipped with the package: every learner must pass it.

``check_learner(learner, settings=None)`` takes an ``agents.learner_registry.Learner``
(or a name ``get_learner`` resolves: ``daedalus``, a registered name, ``module:attr``)
and raises ``AssertionError`` naming the broken rule. On a tiny corridor (8 robots,
lj, heterogeneous mutation rates, two environments) it holds:

- *shapes*: ``init`` keeps ``state`` an ``agents.mind.MindState`` whose ``learner``
  arrays have the leading robot axis (``MindState.select`` slices them), and ``learn``
  keeps ``rules (N, G)`` within the law's bounds, ``rules_version`` non-decreasing;
- *determinism*: two ``world.online.OnlineEngine`` runs of the same seeds give the same
  poses, rules, worthiness, rates and learner arrays every tick;
- *the outbox*: every kind is one of ``agents.radio.FIELDS`` with equal-length rows and
  ``send`` inside the state; ``radio.route_stacked`` routes it, and one robot's
  ``radio.outbox_to_messages`` passes the world's ``ActionMsg`` decoder;
- *the wire*: ``mind_config_of(mind_config_map(cfg)) == cfg`` (the learner's name and
  settings map cross to an agent), and the map is msgpack-able;
- *the two paths*: one-robot minds (``mind_step`` with N = 1, the config decoded from
  the wire, message maps through the ``ActionMsg`` codec and ``world.medium.route``:
  an agent process's tick, without processes) equal ``OnlineEngine``'s batch path:
  the same poses every tick, the same rules, worthiness and rates at the end.

It lives in ``world`` because it drives the batch engine (``agents`` imports nothing
of ``world``); tests/test_learner.py holds the same equality for DAEDALUS at length.
"""

from __future__ import annotations

from dataclasses import replace

import msgpack
import numpy as np

from agents import params, radio
from agents.learner_registry import (
    BUILTIN,
    Learner,
    get_learner,
    init_learner,
    learn,
    learner_config,
    register_learner,
)
from agents.mind import MindState, initial_state, mind_step
from agents.mind_config import mind_config_map, mind_config_of
from agents.perception import Perception
from agents.protocol.tick import ActionMsg
from world import medium, scenario
from world.engine import BatchEngine
from world.online import OnlineEngine, OnlineSetup, start_rules

SEEDS = (11, 12)


def _resolve(learner) -> str:
    """The name the check runs the learner by (registering an unregistered object)."""
    if isinstance(learner, str):
        get_learner(learner)
        return learner
    assert isinstance(learner, Learner), f"a learner is a Learner, got {type(learner)}"
    if learner.name != BUILTIN:
        try:
            known = get_learner(learner.name)
        except ValueError:
            known = None
        if known is not learner:
            register_learner(learner)
    return learner.name


def _snapshot(oe: OnlineEngine) -> tuple:
    s = oe.state
    return (oe.eng.pos.copy(), s.rules.copy(), s.worthiness.copy(), s.mutation_rate.copy(),
            s.rules_version.copy(), {k: np.array(v) for k, v in s.learner.items()})


def _same(a: tuple, b: tuple) -> bool:
    if not all(np.array_equal(x, y) for x, y in zip(a[:5], b[:5])):
        return False
    return a[5].keys() == b[5].keys() and all(np.array_equal(a[5][k], b[5][k]) for k in a[5])


def _check_state(state, n: int, g: int, spec, before: np.ndarray | None) -> None:
    assert isinstance(state, MindState), "init and learn must return the MindState"
    assert state.rules.shape == (n, g), f"rules must stay (N, G) = {(n, g)}"
    assert np.all(state.rules >= spec.low) and np.all(state.rules <= spec.high), \
        "rules must stay within the law's bounds"
    for k, v in state.learner.items():
        assert isinstance(v, np.ndarray) and v.shape[:1] == (n,), \
            f"state.learner[{k!r}] must be an array with leading axis N = {n}"
    if before is not None:
        assert np.all(state.rules_version >= before), "rules_version must not decrease"


def _check_outbox(outbox: dict, n: int, g: int) -> int:
    assert isinstance(outbox, dict) and set(outbox) == set(radio.FIELDS), \
        "the outbox must hold the kinds of agents.radio.FIELDS"
    rows = 0
    for kind, r in outbox.items():
        names = {"send", "to"} | {f for f, _ in radio.FIELDS[kind]}
        assert set(r) == names, f"outbox[{kind!r}] fields must be {sorted(names)}"
        m = len(r["send"])
        for f, v in r.items():
            want = (m, g) if f == "g" else (m,)
            assert np.shape(v) == want, f"outbox[{kind!r}][{f!r}] must be {want}"
        assert np.all((r["send"] >= 0) & (r["send"] < n)), f"outbox[{kind!r}] send outside"
        assert np.all(r["to"] >= -1), f"outbox[{kind!r}] to must be a robot id or -1"
        rows += m
    return rows


def _agents_path(sc, seed: int, setup: OnlineSetup, cfg, ticks: int):
    """Per-robot minds (N = 1) with message maps: an agent process's tick in memory."""
    rules, rates = start_rules(sc, setup, seed)
    eng = BatchEngine(sc, [seed], rules[None], mode="reference")
    cfg = replace(eng.cfg, learner=cfg.learner)
    wire = mind_config_of(mind_config_map(cfg))  # what an agent would compute with
    n = eng.N
    minds = [init_learner(initial_state(np.array([k]), seed, rules[k:k + 1],
                                        eng.spin[0, k:k + 1], rates[k]), wire)
             for k in range(n)]
    inbox: dict[int, list[dict]] = {}
    poses = []
    for t in range(ticks):
        p = eng.perception(0)
        vis = eng.visibility(0, sc.radio_range)
        commands = np.zeros((1, n, eng.D))
        outboxes = {}
        for k in range(n):
            one = Perception(**{f: getattr(p, f)[k:k + 1] for f in p.__dataclass_fields__})
            minds[k], cmd, ob = mind_step(minds[k], one, inbox.get(k, []), t, wire)
            commands[0, k] = cmd[0]
            msgs = radio.outbox_to_messages(ob)
            data = ActionMsg("c", t, k, cmd[0], msgs).encode()
            got = ActionMsg.decode(data, "c", n, eng.D, sc.robots_vmax * (1 + 1e-9)).outbox
            if got:
                outboxes[k] = got
        eng.apply(commands, np.ones((1, n), bool))
        inbox = medium.route(outboxes, vis)
        poses.append(eng.pos[0].copy())
    return poses, minds


def check_learner(learner, settings=None, *, ticks: int = 40, robots: int = 8,
                  rules: str = "lj") -> dict:
    """Run the checks above; returns ``{"changed": robots whose rules changed,
    "messages": outbox rows sent, "ticks": ticks}``. ``settings``: the learner's
    settings (object or map; None: its defaults)."""
    name = _resolve(learner)
    lc = learner_config(name, settings)
    sc = scenario.load("corridor", robots_count=robots, world_steps=10 * ticks)
    setup = OnlineSetup(params.load(rules), lc, "heterogeneous")
    a, b = OnlineEngine(sc, SEEDS, setup), OnlineEngine(sc, SEEDS, setup)
    n, g = a.state.n, a.state.rules.shape[1]
    spec = a.eng.spec
    _check_state(a.state, n, g, spec, None)
    assert _same(_snapshot(a), _snapshot(b)), "init must be deterministic"
    sub = a.state.select(np.arange(0, n, 2))
    assert sub.n == (n + 1) // 2, "MindState.select must slice the learner's arrays"

    # the outbox of one batch step, before the engine filters finished environments
    probe = OnlineEngine(sc, SEEDS, setup)
    before = probe.state.rules_version.copy()
    st, outbox = learn(probe.state, probe._inputs(), probe.inbox, 0, probe.cfg)
    _check_state(st, n, g, spec, before)
    messages = _check_outbox(outbox, n, g)
    routed = radio.route_stacked(outbox, probe._radio())
    assert set(routed) == set(radio.FIELDS), "route_stacked must deliver every kind"

    for t in range(ticks):
        before = a.state.rules_version.copy()
        a.step()
        b.step()
        _check_state(a.state, n, g, spec, before)
        assert _same(_snapshot(a), _snapshot(b)), f"not deterministic at tick {t + 1}"

    m = mind_config_map(a.cfg)
    msgpack.packb(m, use_bin_type=True)  # the join reply carries it
    assert mind_config_of(m) == a.cfg, "mind_config_of(mind_config_map(cfg)) must be cfg"

    poses, minds = _agents_path(sc, SEEDS[0], setup, a.cfg, ticks)
    one = OnlineEngine(sc, SEEDS[:1], setup)
    for t in range(ticks):
        one.step()
        assert np.array_equal(one.eng.pos[0], poses[t]), \
            f"agent path and batch path differ at tick {t + 1}"
    for k, mind in enumerate(minds):
        assert np.array_equal(one.state.rules[k], mind.rules[0]), f"robot {k}: rules differ"
        assert one.state.worthiness[k] == mind.worthiness[0], f"robot {k}: worthiness differs"
        assert one.state.mutation_rate[k] == mind.mutation_rate[0], f"robot {k}: rate differs"
        assert one.state.rules_version[k] == mind.rules_version[0], f"robot {k}: version"
    return {"changed": int((a.state.rules_version > 0).sum()), "messages": messages,
            "ticks": ticks}
