"""The opt-in tick profile: each part of a perception's handling timed on the thread's
CPU clock, written when the agent stops, read back as medians over agents."""

from __future__ import annotations

import json

from agents.lifecycle import TickGate
from agents.tick_profile import PARTS, PROFILE_ENV, TickProfile, read_profiles
from tests.fake_sample import FakeSample


def _burn(n: int) -> int:
    return sum(i * i for i in range(n))


def test_each_part_is_timed_and_an_unanswered_perception_sends_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv(PROFILE_ENV, str(tmp_path))
    prof = TickProfile.from_env(7)
    sent = []

    def answer(data: bytes):
        _burn(20_000)  # the answer costs far more than the receive
        return None if data == b"skip" else data.upper()

    gate = TickGate()
    cb = prof.callback(gate, answer, sent.append)
    for data in (b"a", b"skip", b"b"):
        cb(FakeSample(data))
    assert sent == [b"A", b"B"] and prof.ticks == 3
    gate.close()  # the agent undeclares: a late perception is neither answered nor sent
    cb(FakeSample(b"c"))
    assert sent == [b"A", b"B"] and prof.ticks == 3
    prof.write()
    got = json.loads((tmp_path / "agent-7.json").read_text())
    assert got["ticks"] == 3 and set(got["us"]) == set(PARTS)
    assert got["us"]["answer"] > got["us"]["receive"]
    TickProfile(tmp_path, 8).write()  # no perception: no file
    assert not (tmp_path / "agent-8.json").exists()


def test_profiles_are_read_as_medians_over_agents(tmp_path, monkeypatch):
    monkeypatch.delenv(PROFILE_ENV, raising=False)
    assert TickProfile.from_env(1) is None and read_profiles(tmp_path) is None
    for k, us in enumerate((10.0, 30.0, 20.0)):
        (tmp_path / f"agent-{k}.json").write_text(json.dumps(
            {"ticks": 5, "us": {"receive": us, "answer": 2 * us, "send": 3 * us}}))
    (tmp_path / "agent-9.json").write_text("not json")  # a torn file is skipped
    assert read_profiles(tmp_path) == {"agents": 3, "receive": 20.0, "answer": 40.0,
                                       "send": 60.0}
