"""The tick codec without numpy equals the numpy one, and the plain agent tick equals the mind.

The world encodes every perception by slicing its batch arrays; the agent validates it
into Python values and runs the controller on Python floats. Both must give exactly
what the dataclass codec and the vectorized mind give, on real world states.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents import params
from agents.mind import MindConfig, control
from agents.mind_one import control_any, control_lists
from agents.perception import Perception
from agents.protocol.messages import (
    FLAG_ACTIVE,
    FLAG_AT_GOAL,
    FLAG_DAMAGED,
    FLAG_HIT,
    ActionMsg,
    PerceptionMsg,
    ProtocolError,
)
from agents.protocol.tick import ActionBuffer, encode_perceptions, read_perception
from world import scenario
from world.engine import BatchEngine
from world.process import _with_visible

CASES = [
    ("field", {}),  # obstacles in sight
    # rules evolved under the particle goal bring the swarm to obstacles within the 60
    # ticks stepped (the shipped Newtonian set is slow), so the obstacle slices are used
    ("field", {"controller_law": "newtonian", "robots_formation": "square",
               "goal_model": "particle", "rules": "newtonian-evolved-particle"}),
    ("field", {"obstacles_safety_zone": True, "robots_count": 60, "obstacles_occlusion": True}),
    ("corridor", {"robots_count": 40}),
]
INBOX = {3: [{"k": "beacon", "to": -1, "from": 4, "w": 990.0, "mu": 0.05, "mv": True,
              "rv": 3}],
         5: [{"k": "rules", "to": 5, "from": 1, "what": "gr", "g": np.arange(13.0),
              "mu": 0.1, "w": 10.0, "rv": 2}]}


def _state(name, over, ticks=60):
    over = dict(over)
    rules = over.pop("rules", "default")
    sc = scenario.load(name, **over)
    eng = BatchEngine(sc, [7], params.load(sc.controller_law, rules), mode="reference")
    for _ in range(ticks):
        eng.step()
    vis = eng.visibility(0, sc.sensor_range)
    p = _with_visible(eng, vis)
    flags = (p.hit * FLAG_HIT | p.damaged * FLAG_DAMAGED | p.at_goal * FLAG_AT_GOAL
             | p.active * FLAG_ACTIVE).astype(int)
    return sc, eng, p, flags


def _one(p, flags, k, inbox):
    c, oc = int((p.robot_id[k] >= 0).sum()), int((p.obstacle_radius[k] > 0).sum())
    return PerceptionMsg("r", 9, k, p.velocity.shape[0], p.velocity[k], p.goal[k],
                         p.robot_id[k, :c], p.robot_rel[k, :c], p.robot_spin[k, :c],
                         p.obstacle_rel[k, :oc], p.obstacle_radius[k, :oc], int(flags[k]),
                         int(p.stage[k]), inbox=inbox)


@pytest.mark.parametrize("name,over", CASES)
def test_batch_encode_is_byte_identical_and_reads_back(name, over):
    sc, eng, p, flags = _state(name, over)
    ids = list(range(0, eng.N, 2))
    seen_obstacles = 0
    for k, data in zip(ids, encode_perceptions("r", 9, eng.N, p, flags, ids, INBOX)):
        assert data == _one(p, flags, k, INBOX.get(k, [])).encode()
        v = read_perception(data, "r", k)
        m = PerceptionMsg.decode(data, "r", k)
        assert v.robot_id == m.robot_id.tolist() and v.vel == m.vel.tolist()
        assert v.obstacle_rel == m.obstacle_rel.ravel().tolist()
        seen_obstacles += len(v.obstacle_radius)
    assert name != "field" or seen_obstacles > 0  # the obstacle slices were exercised


@pytest.mark.parametrize("name,over", CASES)
def test_plain_controller_equals_the_vectorized_mind(name, over):
    """Every robot's command from the wire equals ``mind.control`` over all N, bit for bit."""
    sc, eng, p, flags = _state(name, over)
    cfg = eng.cfg
    assert isinstance(cfg, MindConfig)
    rules, spin = eng.rules()[0], eng.spin[0]
    want = control(cfg, rules, spin, p)
    ids = list(range(eng.N))
    for k, data in zip(ids, encode_perceptions("r", 9, eng.N, p, flags, ids, {})):
        v = read_perception(data, "r", k)
        got = control_lists(cfg, rules[k].tolist(), int(spin[k]), v.vel, v.goal, v.robot_rel,
                            v.robot_id, v.robot_spin, v.obstacle_rel, v.obstacle_radius,
                            bool(v.flags & FLAG_ACTIVE))
        assert got == want[k].tolist(), k
        # the plane path and the general one are the same arithmetic
        assert control_any(cfg, rules[k].tolist(), int(spin[k]), v.vel, v.goal, v.robot_rel,
                           v.robot_id, v.robot_spin, v.obstacle_rel, v.obstacle_radius,
                           bool(v.flags & FLAG_ACTIVE)) == got, k


def test_one_robot_perception_path_equals_too():
    """``control`` with N = 1 (the agent's full path, used with a learner) is the same."""
    sc, eng, p, flags = _state("field", {})
    want = control(eng.cfg, eng.rules()[0], eng.spin[0], p)
    for k in range(0, eng.N, 5):
        one = Perception(*(getattr(p, f)[k:k + 1] for f in Perception.__dataclass_fields__))
        got = control(eng.cfg, eng.rules()[0][k:k + 1], eng.spin[0][k:k + 1], one)
        assert np.array_equal(got[0], want[k])


def test_the_action_buffer_writes_what_the_message_encodes():
    buf = ActionBuffer("run-7", 12, 2, 815.5, 0.03, 4)
    for tick, cmd in ((0, [0.0, 0.0]), (9, [0.25, -1.5]), (2**40, [1e-300, -0.0])):
        assert buf.encode(tick, cmd) == ActionMsg("run-7", tick, 12, cmd, worthiness=815.5,
                                                  mutation_rate=0.03,
                                                  rules_version=4).encode()


def test_action_with_a_list_command_round_trips_and_is_checked():
    b = ActionMsg("r", 4, 2, [3.0, -4.0], worthiness=7.0).encode()
    assert b == ActionMsg("r", 4, 2, np.array([3.0, -4.0]), worthiness=7.0).encode()
    a = ActionMsg.decode(b, "r", 10, 2, 5.0)
    assert a.command == [3.0, -4.0] and a.worthiness == 7.0
    with pytest.raises(ProtocolError, match="above vmax"):
        ActionMsg.decode(b, "r", 10, 2, 4.9)
    with pytest.raises(ProtocolError, match="non-finite"):
        ActionMsg.decode(ActionMsg("r", 4, 2, [float("nan"), 0.0]).encode(), "r", 10, 2, 5.0)
