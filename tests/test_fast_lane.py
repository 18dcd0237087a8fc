"""The perception callback's fast lane answers exactly what the full path answers.

``agents.lifecycle.fast_callback`` answers a perception with the compiled plain tick in
one Python frame while the gate holds a compiled tick's parts; everything else goes to
the full path. The lane's answer (the record put, the body's command) equals the
compiled tick's own; a record it does not answer, a message too large, a closed or
disarmed gate send the perception to the full path; a close empties the lane for good.
"""

from __future__ import annotations

import threading

import pytest

from agents import tick_native
from agents.body import SimBody
from agents.lifecycle import TickGate, fast_callback
from agents.mind_one import plane_ints, plane_reals
from agents.protocol.tick import encode_perceptions
from tests.fake_sample import FakeSample
from tests.test_tick_codec import _state

RUN = "r"


@pytest.fixture(scope="module")
def world():
    """(compiled tick of robot 0, robot 0's perception, robot 1's perception)."""
    sc, eng, p, flags = _state("corridor", {})
    cfg, rules, spin = eng.cfg, eng.rules()[0], eng.spin[0]
    msgs = encode_perceptions(RUN, 12, eng.N, p, flags, [0, 1], {})
    nt = tick_native.NativeTick(tick_native.load(), RUN, 0, plane_ints(cfg), plane_reals(cfg),
                                rules[0].tolist(), int(spin[0]), 990.0, 0.05, 3)
    return nt, msgs[0], msgs[1]


def _lane(nt=None, max_size=1 << 22):
    gate, body, put, slow = TickGate(), SimBody(), [], []
    cb = fast_callback(gate, put.append, body.act, slow.append, max_size)
    if nt is not None:
        gate.arm(nt.parts)
    return gate, body, put, slow, cb


def test_the_lane_answers_what_the_compiled_tick_answers(world):
    nt, mine, _other = world
    record, tick, command = nt(mine)
    gate, body, put, slow, cb = _lane(nt)
    cb(FakeSample(mine))
    assert put == [record] and slow == [] and gate.count == [1]
    assert body.last_command == tuple(command) and tick == 12


def test_an_unarmed_gate_sends_every_perception_to_the_full_path(world):
    nt, mine, _other = world
    gate, body, put, slow, cb = _lane()
    cb(FakeSample(mine))
    assert put == [] and slow == [mine] and gate.count == [0]
    assert body.last_command is None


def test_what_the_compiled_tick_refuses_takes_the_full_path(world):
    nt, _mine, other = world
    gate, body, put, slow, cb = _lane(nt)
    cb(FakeSample(other))  # robot 1's perception: robot 0's tick does not answer it
    cb(FakeSample(b"\x00" * 5))
    assert put == [] and slow == [other, b"\x00" * 5] and gate.count == [0]


def test_a_message_over_the_limit_takes_the_full_path(world):
    nt, mine, _other = world
    gate, body, put, slow, cb = _lane(nt, max_size=len(mine) - 1)
    cb(FakeSample(mine))
    assert put == [] and slow == [mine]


def test_disarming_and_closing_empty_the_lane_for_good(world):
    nt, mine, _other = world
    gate, body, put, slow, cb = _lane(nt)
    gate.arm(None)
    cb(FakeSample(mine))
    assert put == [] and slow == [mine]
    gate.arm(nt.parts)
    gate.close()
    gate.arm(nt.parts)  # a late arm (a join adopted while closing) cannot reopen it
    cb(FakeSample(mine))
    assert put == [] and slow == [mine, mine] and gate.fast == [None]
    with gate as open_:
        assert open_ is False


def test_close_waits_for_the_fast_tick_in_flight(world):
    """A put in flight holds the gate: close returns only after it, and no put follows."""
    nt, mine, _other = world
    entered, release, order = threading.Event(), threading.Event(), []

    def put(data: bytes) -> None:
        entered.set()
        release.wait(5)
        order.append("put")

    gate = TickGate()
    cb = fast_callback(gate, put, SimBody().act, lambda d: order.append("slow"), 1 << 22)
    gate.arm(nt.parts)
    t = threading.Thread(target=cb, args=(FakeSample(mine),))
    t.start()
    assert entered.wait(5)
    closer = threading.Thread(target=lambda: (gate.close(), order.append("closed")))
    closer.start()
    closer.join(0.2)
    assert closer.is_alive()  # waiting for the put
    release.set()
    t.join(5)
    closer.join(5)
    cb(FakeSample(mine))
    assert order == ["put", "closed", "slow"]
