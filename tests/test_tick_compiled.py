"""The compiled plain tick answers exactly what the Python path answers, and nothing else.

``agents.tick_native`` runs ``agents.plane.answer_record`` compiled into a shared library:
on real world states its action record is byte-identical to the Python path's
(validate, the controller, ``ActionBuffer``), and on thousands of broken records it never
answers one the Python validator refuses (it may hand a record back: the Python path
then reads it). An agent process loads it without numba.
"""

from __future__ import annotations

import math
import random
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents import plane, tick_native
from agents.genome import LENNARD_JONES
from agents.mind_one import control_lists, plane_ints, plane_reals
from agents.protocol import messages, tick
from agents.protocol.messages import FLAG_ACTIVE, ProtocolError
from agents.protocol.tick import ActionBuffer, encode_perceptions, read_perception
from tests import tick_wire
from tests.test_tick_codec import CASES, INBOX, _state

RUN = "r"
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fn():
    return tick_native.load()


def _ticks(fn, cfg, rules, spin, k):
    ct = tick_native.NativeTick(fn, RUN, k, plane_ints(cfg), plane_reals(cfg),
                                    rules[k].tolist(), int(spin[k]), 990.0, 0.05, 3)
    return ct, ActionBuffer(RUN, k, 2, 990.0, 0.05, 3)


def _python(cfg, rules, spin, k, data):
    """What the agent's Python path answers: (action record, tick, command)."""
    v = read_perception(data, RUN, k)
    cmd = control_lists(cfg, rules[k].tolist(), int(spin[k]), v.vel, v.goal, v.robot_rel,
                        v.robot_id, v.robot_spin, v.obstacle_rel, v.obstacle_radius,
                        bool(v.flags & FLAG_ACTIVE))
    return v, cmd


def test_the_plain_module_names_the_wire_constants():
    assert plane.LJ == LENNARD_JONES
    assert plane.FLAG_ACTIVE == messages.FLAG_ACTIVE
    assert plane.HEAD == tick.PERCEPTION.size


@pytest.mark.parametrize("name,over", CASES)
def test_compiled_answer_is_byte_identical_to_the_python_path(fn, name, over):
    sc, eng, p, flags = _state(name, over)
    cfg, rules, spin = eng.cfg, eng.rules()[0], eng.spin[0]
    ids = list(range(eng.N))
    answered = 0
    for k, data in zip(ids, encode_perceptions(RUN, 9 + 2**40, eng.N, p, flags, ids, {})):
        ct, buf = _ticks(fn, cfg, rules, spin, k)
        v, cmd = _python(cfg, rules, spin, k, data)
        got = ct(data)
        assert got is not None, k
        record, t, command = got
        assert t == v.tick and list(command) == cmd, k
        assert record == buf.encode(v.tick, cmd), k
        answered += 1
    assert answered == eng.N


def test_what_the_python_path_must_read_is_handed_back(fn):
    """An inbox, a pause, another robot's or run's record: the compiled tick does not
    answer (the Python path reads the inbox, stops the body, or refuses)."""
    sc, eng, p, flags = _state("field", {})
    cfg, rules, spin = eng.cfg, eng.rules()[0], eng.spin[0]
    k = 3
    ct, _ = _ticks(fn, cfg, rules, spin, k)
    assert ct(encode_perceptions(RUN, 9, eng.N, p, flags, [k], {})[0]) is not None
    assert ct(encode_perceptions(RUN, 9, eng.N, p, flags, [k], INBOX)[0]) is None
    assert ct(encode_perceptions(RUN, 9, eng.N, p, flags, [k], {}, paused=True)[0]) is None
    assert ct(encode_perceptions("other", 9, eng.N, p, flags, [k], {})[0]) is None
    other, _ = _ticks(fn, cfg, rules, spin, k + 1)
    assert other(encode_perceptions(RUN, 9, eng.N, p, flags, [k], {})[0]) is None


def _mutants(valid: list[bytes], count: int, seed: int):
    """Records broken at random: a byte flipped, cut or grown, a header value or a float
    replaced (often by an edge: 0, -1, the limits, NaN, infinities), ids reordered."""
    rnd = random.Random(seed)
    edges = [0, 1, -1, 2, 3, 255, 256, 1000, 1001, 2**31 - 1, 2**31, 2**32 - 1, 2**62,
             2**62 + 1, 2**63 - 1, -(2**63)]
    floats = [math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, -0.0, 5e-324]
    for _ in range(count):
        data = rnd.choice(valid)
        kind = rnd.randrange(5)
        if kind == 0:  # flip bytes
            b = bytearray(data)
            for _ in range(rnd.randint(1, 3)):
                b[rnd.randrange(len(b))] = rnd.randrange(256)
            yield bytes(b)
        elif kind == 1:  # cut or grow
            yield data[:rnd.randrange(len(data))] if rnd.random() < 0.7 else data + b"\0" * 8
        elif kind == 2:  # a header value
            p = tick_wire.parts(data)
            field = rnd.choice(tick_wire.P_HEADER[2:])
            fmt = tick.PERCEPTION.format[1:][tick_wire.P_HEADER.index(field) + 1]
            bits = {"B": 8, "H": 16, "I": 32, "q": 64}[fmt]
            v = rnd.choice(edges)
            v = v % (1 << bits) if fmt != "q" else max(min(v, 2**63 - 1), -(2**63))
            yield tick_wire.join(p, **{field: v})
        elif kind == 3:  # a float
            p = tick_wire.parts(data)
            if p["floats"]:
                fl = list(p["floats"])
                fl[rnd.randrange(len(fl))] = rnd.choice(floats)
                p["floats"] = fl
            yield tick_wire.join(p)
        else:  # neighbour ids out of order, or out of range
            p = tick_wire.parts(data)
            if p["rid"]:
                rid = list(p["rid"])
                rid[rnd.randrange(len(rid))] = rnd.choice([-1, 0, p["n"], p["n"] - 1, rid[0]])
                p["rid"] = rid
            yield tick_wire.join(p)


def test_no_broken_record_is_answered_that_the_python_path_refuses(fn):
    sc, eng, p, flags = _state("field", {"obstacles_safety_zone": True})
    cfg, rules, spin = eng.cfg, eng.rules()[0], eng.spin[0]
    k = int(np.argmax((p.obstacle_radius > 0).sum(axis=1) + (p.robot_id >= 0).sum(axis=1)))
    valid = encode_perceptions(RUN, 9, eng.N, p, flags, [k], {})
    ct, buf = _ticks(fn, cfg, rules, spin, k)
    answered = refused = handed_back = 0
    for data in _mutants(valid, 4000, seed=20261224):
        got = ct(data)
        try:
            v, cmd = _python(cfg, rules, spin, k, data)
        except ProtocolError:
            assert got is None, tick_wire.parts(data) if len(data) > 36 else data
            refused += 1
            continue
        if got is None:  # e.g. a command that is not finite: the body refuses it there
            handed_back += 1
            continue
        assert got == (buf.encode(v.tick, cmd), v.tick, tuple(cmd))
        answered += 1
    assert refused > 2000 and answered > 100, (refused, answered, handed_back)


def test_an_agent_process_loads_it_without_numba(fn):
    """The library is loaded by ctypes alone: numba stays out of a ticking agent."""
    code = ("import sys; from agents import tick_native; tick_native.load(build_missing=False);"
            " print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_a_changed_source_is_another_library(tmp_path, monkeypatch):
    """The library's name hashes the source it is compiled from: an edit of
    agents/plane.py cannot leave a stale library in use."""
    before = tick_native.library_path()
    copy = tmp_path / "plane.py"
    copy.write_bytes(Path(plane.__file__).read_bytes() + b"\n# edited\n")
    monkeypatch.setattr(plane, "__file__", str(copy))
    tick_native.library_path.cache_clear()
    try:
        assert tick_native.library_path() != before
    finally:
        tick_native.library_path.cache_clear()
