"""The scenario's ``[goal] model``: particle (default), constant pull, true distance.

Each model is one law in ``agents.laws``, ``agents.mind_one`` and the batch kernel, held
equal bit for bit here: kernel vs reference engine, the numpy controller vs the
one-robot float path, and the agent's wire config + plain tick vs the kernel.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents import laws, params
from agents.genome import LENNARD_JONES, LJ_SPEC, NEWTONIAN, NEWTONIAN_SPEC
from agents.mind import MindConfig, control
from agents.mind_config import mind_config_map, mind_config_of
from agents.mind_one import control_lists
from agents.protocol.messages import (
    FLAG_ACTIVE,
    ProtocolError,
)
from agents.protocol.tick import encode_perceptions, read_perception
from tests.test_tick_codec import _state as tick_state
from world import scenario
from world.engine import BatchEngine
from world.kernel import laws as kernels
from world.online import OnlineEngine, OnlineSetup

MODELS = ("particle", "constant", "true-distance")
R = 50.0


def test_knob_is_listed_validated_and_defaults_to_constant():
    """The scenario default is the thesis' text (issue 13); laws.goal_robot's own
    default argument stays the particle reading."""
    sc = scenario.load("field")
    assert sc.goal_model == "constant" and sc.to_dict()["goal"]["model"] == "constant"
    assert any(k.section == "goal" and k.key == "model" for k in scenario.KNOBS)
    assert scenario.load("field", goal_model="constant").goal_model == "constant"
    with pytest.raises(scenario.ScenarioError, match=r"\[goal\] model"):
        scenario.load("field", goal_model="far")
    with pytest.raises(ValueError, match="goal_model"):
        MindConfig(goal_model=3)
    with pytest.raises(ValueError, match="goal model"):
        laws.goal_robot(LENNARD_JONES, params.load("lj"), np.array([10.0]), R, 7)


@pytest.mark.parametrize("law,spec", [(LENNARD_JONES, LJ_SPEC), (NEWTONIAN, NEWTONIAN_SPEC)])
def test_goal_law_twins_are_bit_identical_for_every_model(law, spec):
    rng = np.random.default_rng(5)
    for _ in range(200):
        g = spec.low + rng.uniform(size=spec.size) * (spec.high - spec.low)
        gp = np.zeros(13)
        gp[: spec.size] = g
        r = float(rng.uniform(0.5, 2000.0))
        for model in range(3):
            want = laws.goal_robot(law, g, np.array(r), R, model)
            assert kernels.goal_robot(law, gp, r, R, model) == want, (model, r)
        # the default is today's law, unchanged
        r_eff = min(r, laws.GOAL_APPARENT_RANGE * R)
        assert laws.goal_robot(law, g, np.array(r), R) == laws.pair_magnitude(
            law, g, 2 * spec.block, np.array(r_eff), R)


@pytest.mark.parametrize("law,spec", [(LENNARD_JONES, LJ_SPEC), (NEWTONIAN, NEWTONIAN_SPEC)])
def test_models_mean_what_they_say(law, spec):
    g = params.load("lj" if law == LENNARD_JONES else "newtonian").copy()
    if law == NEWTONIAN:  # a weak, steep pull, so that it fades far away (not clamped)
        g[2 * spec.block], g[2 * spec.block + 1] = 100.0, 2.0
    fmax = g[3 * spec.block - 1]
    r = np.array([1.0, 10.0, R, 5 * R, 100 * R])
    const = laws.goal_robot(law, g, r, R, laws.GOAL_CONSTANT)
    assert np.all(const == -fmax), "an attractive pull of fmax_g at every distance"
    true = laws.goal_robot(law, g, r, R, laws.GOAL_TRUE_DISTANCE)
    part = laws.goal_robot(law, g, r, R, laws.GOAL_PARTICLE)
    assert np.array_equal(true[:3], part[:3])  # within 1.5 R the two agree
    assert abs(true[-1]) < abs(part[-1])  # far away the true law fades, the particle's not
    assert part[0] > 0 > const[0]  # at the goal the particle repels, the constant pulls


CASES = [(law, model) for law in ("lj", "newtonian") for model in MODELS]


@pytest.mark.parametrize("law,model", CASES)
def test_kernel_equals_reference_for_each_goal_model(law, model):
    sc = scenario.load("field", controller_law=law, goal_model=model, robots_count=16,
                       obstacles_count=30, world_steps=30)
    rules = params.load(law)
    fast = BatchEngine(sc, [3, 11], rules)
    ref = BatchEngine(sc, [3, 11], rules, mode="reference")
    assert fast.cfg.goal_model == laws.GOAL_MODELS[model]
    for _ in range(25):
        a, b = fast.step(), ref.step()
        assert np.array_equal(fast.pos, ref.pos) and np.array_equal(fast.vel, ref.vel)
        assert np.array_equal(a.at_goal, b.at_goal) and np.array_equal(a.hit, b.hit)


def test_the_models_move_the_swarm_differently():
    pos = {}
    for model in MODELS:
        sc = scenario.load("field", goal_model=model, robots_count=12, obstacles_count=0)
        eng = BatchEngine(sc, [4], params.load("lj"))
        for _ in range(20):
            eng.step()
        pos[model] = eng.pos.copy()
    # far from the goal the particle's pull is saturated at fmax_g: the constant pull
    assert np.array_equal(pos["particle"], pos["constant"])
    assert not np.array_equal(pos["particle"], pos["true-distance"])


def _state(law, model, ticks=20):
    """A reference engine after ``ticks`` steps and its perception (test_tick_codec's)."""
    return tick_state("field", dict(controller_law=law, goal_model=model, robots_count=16,
                                    obstacles_count=30), ticks)


@pytest.mark.parametrize("law,model", CASES)
def test_agent_plain_tick_with_the_wire_config_equals_the_kernel(law, model):
    """The world sends the mind map; the agent's config from it, its float controller on
    the encoded perception, and the world's body give the kernel's step, bit for bit."""
    sc, ref, p, flags = _state(law, model)
    wire = mind_config_map(ref.cfg)
    cfg = mind_config_of(wire)
    assert cfg == ref.cfg and cfg.goal_model == laws.GOAL_MODELS[model]
    rules, spin = ref.rules()[0], ref.spin[0]
    want = control(ref.cfg, rules, spin, p)  # the numpy controller over all N
    commands = np.zeros((1, ref.N, ref.D))
    ids = list(range(ref.N))
    for k, data in zip(ids, encode_perceptions("r", 9, ref.N, p, flags, ids, {})):
        v = read_perception(data, "r", k)
        commands[0, k] = control_lists(cfg, rules[k].tolist(), int(spin[k]), v.vel, v.goal,
                                       v.robot_rel, v.robot_id, v.robot_spin, v.obstacle_rel,
                                       v.obstacle_radius, bool(v.flags & FLAG_ACTIVE))
        assert commands[0, k].tolist() == want[k].tolist(), k
    fast = BatchEngine(sc, [7], params.load(law))
    for _ in range(20):
        fast.step()
    assert np.array_equal(fast.pos, ref.pos)
    fast.step()
    ref.apply(commands, np.ones((1, ref.N), bool))
    assert np.array_equal(fast.pos, ref.pos) and np.array_equal(fast.vel, ref.vel)


def test_bad_goal_model_on_the_wire_is_refused():
    wire = mind_config_map(MindConfig())
    assert wire["goal_model"] == 0
    old = {k: v for k, v in wire.items() if k != "goal_model"}
    assert mind_config_of(old).goal_model == 0  # a map without it: the default
    for bad in (5, "constant", True, 1.0):
        with pytest.raises(ProtocolError, match="goal_model"):
            mind_config_of({**wire, "goal_model": bad})


def test_online_batch_driver_uses_the_scenario_goal_model():
    from agents.learner import LearnerConfig

    sc = scenario.load("corridor", goal_model="constant", robots_count=10, world_steps=20)
    oe = OnlineEngine(sc, [2], OnlineSetup(params.load("lj"), LearnerConfig(survival="receive")))
    assert oe.cfg.goal_model == oe.eng.cfg.goal_model == laws.GOAL_CONSTANT
    assert math.isfinite(float(oe.step().lcc[0]))
