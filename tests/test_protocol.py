"""Wire protocol: round trips for every message type; hypothesis fuzz of every decoder."""

from __future__ import annotations

import msgpack
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.protocol import keys
from agents.protocol.messages import (
    ActionMsg,
    CommandMsg,
    JoinReply,
    JoinRequest,
    PerceptionMsg,
    PoseMsg,
    ProtocolError,
    StatusMsg,
)
from tests import tick_wire

PERCEPTION = PerceptionMsg(
    "r1", 7, 3, 60, np.array([1.0, -2.0]), np.array([300.0, 4.0]), np.array([1, 4, 9]),
    np.arange(6.0).reshape(3, 2), np.array([0, 1, 0], np.int8), np.array([[5.0, 6.0]]),
    np.array([30.0]), 9, 2,
    inbox=[{"k": "beacon", "to": -1, "from": 4, "w": 990.0, "mu": 0.05, "mv": True, "rv": 3}],
)


def _decoders():
    return [
        lambda b: PerceptionMsg.decode(b, "r1", 3),
        lambda b: ActionMsg.decode(b, "r1", 60, 2, 30.0),
        lambda b: PoseMsg.decode(b, "r1", 60, 2),
        JoinRequest.decode, JoinReply.decode, StatusMsg.decode, CommandMsg.decode,
    ]


def test_perception_round_trip():
    m = PerceptionMsg.decode(PERCEPTION.encode(), "r1", 3)
    assert m.tick == 7 and m.flags == 9 and m.stage == 2
    assert np.array_equal(m.robot_rel, PERCEPTION.robot_rel)
    assert m.robot_id.tolist() == [1, 4, 9] and m.inbox[0]["from"] == 4


@pytest.mark.parametrize("msg,decode", [
    (ActionMsg("r1", 3, 5, np.array([1.0, 2.0]), outbox=[{"k": "req", "to": 7, "what": "rr"}],
               worthiness=900.0, mutation_rate=0.07, rules_version=2, stuck=True),
     lambda b: ActionMsg.decode(b, "r1", 60, 2, 30.0)),
    (PoseMsg("r1", 3, 5, np.array([1.0, 2.0]), np.array([0.5, 0.0])),
     lambda b: PoseMsg.decode(b, "r1", 60, 2)),
    (JoinRequest("r1", 5, "maxelbot", 1234, {"rules": np.ones(13), "worthiness": 800.0,
                 "mutation_rate": 0.03, "rules_version": 4, "tick": 99}), JoinRequest.decode),
    (JoinReply(True, "r1", 5, seed=2**63 - 5, tick=10, n_robots=60, dim=2, mind={"law": 1},
               rules=np.ones(13), spin=1), JoinReply.decode),
    (JoinReply(False, "r1", 5, reason="taken"), JoinReply.decode),
    (StatusMsg("r1", "paused", 12), StatusMsg.decode),
    (StatusMsg("r1", "waiting", 0, world=2**62 + 1, checkpoint=40), StatusMsg.decode),
    (CommandMsg("r1", "abort", "alice", "test"), CommandMsg.decode),
])
def test_round_trips(msg, decode):
    back = decode(msg.encode())
    for name, value in vars(msg).items():
        got = getattr(back, name)
        if isinstance(value, np.ndarray):
            assert np.array_equal(got, value), name
        elif isinstance(value, dict) and "rules" in value:
            assert np.array_equal(got["rules"], value["rules"])
        else:
            assert got == value, name


def _mutated(**raw):
    return tick_wire.join(tick_wire.parts(PERCEPTION.encode()), **raw)


FLOATS = tick_wire.parts(PERCEPTION.encode())["floats"]  # vel, goal, rrel, orel, orad


@pytest.mark.parametrize("raw,reason", [
    ({"version": 2}, "schema version"),
    ({"magic": b"DA"}, "not a perception"),
    ({"floats": [float("nan")] + FLOATS[1:]}, "non-finite vel"),
    ({"floats": FLOATS[:4] + [float("inf")] + FLOATS[5:]}, "non-finite rrel"),
    ({"rid": [4, 1, 9]}, "bad rid"),
    ({"rid": [1, 4, 99]}, "bad rid"),
    ({"k": 4}, "bad perception size"),
    ({"l": 0}, "bad perception size"),
    ({"id": 4}, "wrong id"),
    ({"run": b"other"}, "wrong run"),
    ({"run": b"\xff\xfe"}, "bad run"),
    ({"tick": -1}, "bad tick"),
    ({"flags": 16}, "bad tick, flags"),
    ({"dim": 4}, "bad dim"),
    ({"floats": FLOATS[:-1] + [-1.0]}, "bad orad"),
    ({"tail": [{"k": "sing", "to": -1, "from": 1}]}, "radio kind"),
    ({"tail": [{"k": "beacon", "to": 70, "from": 1, "w": 1.0, "mu": 0.1, "mv": True,
                "rv": 0}]}, "radio to"),
    ({"tail": b"\xc1"}, "malformed inbox"),
    ({"tail": {"k": "beacon"}}, "bad inbox"),
])
def test_invalid_perceptions_are_rejected_with_a_reason(raw, reason):
    with pytest.raises(ProtocolError, match=reason):
        PerceptionMsg.decode(_mutated(**raw), "r1", 3)


def test_a_valid_rebuilt_perception_is_accepted():
    """The mutations above start from a record the decoder takes back unchanged."""
    assert _mutated() == PERCEPTION.encode()
    PerceptionMsg.decode(_mutated(), "r1", 3)


def test_command_above_vmax_is_rejected():
    b = ActionMsg("r1", 1, 2, np.array([30.0, 1.0])).encode()
    with pytest.raises(ProtocolError, match="above vmax"):
        ActionMsg.decode(b, "r1", 60, 2, 30.0)


@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=512))
def test_decoders_survive_random_bytes(data):
    for decode in _decoders():
        try:
            decode(data)
        except ProtocolError:
            pass


json_like = st.recursive(
    st.none() | st.booleans() | st.integers(-2**40, 2**40) | st.floats() | st.text(max_size=8)
    | st.binary(max_size=40),
    lambda inner: (st.lists(inner, max_size=4)
                   | st.dictionaries(st.text(max_size=6), inner, max_size=6)),
    max_leaves=20,
)


@settings(max_examples=400, deadline=None)
@given(st.dictionaries(st.sampled_from(["v", "t", "run", "id", "tick", "vel", "goal", "rid",
                                        "rrel", "cmd", "inbox", "outbox", "state", "mind",
                                        "verb", "n", "flags", "rules", "w", "mu"]),
                       json_like, max_size=12),
       st.sampled_from(["perception", "action", "pose", "join", "welcome", "status", "command"]))
def test_decoders_survive_wrong_typed_maps(fields, kind):
    fields = {"v": 1, "t": kind, **fields}
    data = msgpack.packb(fields, use_bin_type=True)
    for decode in _decoders():
        try:
            decode(data)
        except ProtocolError:
            pass


def test_keys_are_validated():
    assert keys.perception("r1", 3) == "daedalus/r1/agent/3/perception"
    assert keys.agent_id_of("daedalus/r1/agent/12/action") == 12
    assert keys.agent_id_of("daedalus/r1/alive/agent/5") == 5
    for bad in ("a/b", "*", "", "x$y"):
        with pytest.raises(ValueError):
            keys.perception(bad, 1)
    with pytest.raises(ValueError):
        keys.action("r1", -1)
