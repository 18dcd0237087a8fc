"""A host's columnar perception bundle gives each robot exactly the validated values a
message of its own gives (agents.protocol.bundle against agents.protocol.tick), on real
world states, with inboxes, paused runs and robots that see nothing."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from agents.protocol.bundle import decode_perceptions_columnar, encode_perceptions_columnar
from agents.protocol.messages import ProtocolError
from agents.protocol.tick import encode_perceptions, read_perception
from tests.test_tick_codec import CASES, INBOX, _state


def _plain(view) -> dict:
    """A view's fields with the inbox's arrays as lists (comparable with ==)."""
    d = dataclasses.asdict(view)
    d["inbox"] = [{k: (x.tolist() if isinstance(x, np.ndarray) else x) for k, x in m.items()}
                  for m in d["inbox"]]
    return d


MORE = [*CASES, ("rooms", {"robots_count": 50}), ("field", {"world_dimension": 3})]


@pytest.mark.parametrize("name,over", MORE)
@pytest.mark.parametrize("paused", [False, True])
def test_each_robot_reads_what_its_own_message_gives(name, over, paused):
    _, eng, p, flags = _state(name, over, ticks=40)
    ids = list(range(1, eng.N, 2))
    data = encode_perceptions_columnar("r", 9, "h1-9", eng.N, p, flags, ids, INBOX, paused)
    tick, cols = decode_perceptions_columnar(data, "r", "h1-9")
    views = cols.views()
    assert tick == 9 and [v.id for v in views] == ids
    own = encode_perceptions("r", 9, eng.N, p, flags, ids, INBOX, paused)
    seen = 0
    for v, msg in zip(views, own):
        want = read_perception(msg, "r", v.id)
        assert _plain(v) == _plain(want), v.id
        seen += len(v.robot_id) + len(v.obstacle_radius)
    assert seen > 0  # the neighbour and obstacle columns were exercised


def test_an_empty_host_and_the_envelope_are_checked():
    _, eng, p, flags = _state("field", {}, ticks=5)
    tick, cols = decode_perceptions_columnar(
        encode_perceptions_columnar("r", 3, "h0-0", eng.N, p, flags, [], {}), "r", "h0-0")
    assert tick == 3 and cols.views() == []
    data = encode_perceptions_columnar("r", 3, "h0-9", eng.N, p, flags, [0, 1], {})
    for run, host, why in (("x", "h0-9", "wrong run"), ("r", "h1-9", "wrong host")):
        with pytest.raises(ProtocolError, match=why):
            decode_perceptions_columnar(data, run, host)
    p.robot_rel[0, 0, 0] = np.nan
    p.robot_id[0, 0] = max(p.robot_id[0, 0], 0)
    bad = encode_perceptions_columnar("r", 3, "h0-9", eng.N, p, flags, [0, 1], {})
    with pytest.raises(ProtocolError, match="non-finite rrel"):
        decode_perceptions_columnar(bad, "r", "h0-9")


@pytest.mark.parametrize("name,over", MORE)
def test_a_hosts_robots_stepped_together_command_what_each_commands_alone(name, over):
    """The host's plain path: the bundle's robots padded into one batch for
    ``mind.control`` give each robot the command its own controller gives, bit for bit."""
    from agents.mind import control
    from agents.mind_one import control_lists
    from agents.protocol.messages import FLAG_ACTIVE

    _, eng, p, flags = _state(name, over, ticks=40)
    ids = list(range(0, eng.N, 3))
    _, cols = decode_perceptions_columnar(
        encode_perceptions_columnar("r", 9, "h0-9", eng.N, p, flags, ids, {}), "r", "h0-9")
    rows = np.arange(1, len(ids), 2)  # every other robot of the bundle
    rules, spin = eng.rules()[0], eng.spin[0]
    batch = control(eng.cfg, rules[np.asarray(ids)[rows]], spin[np.asarray(ids)[rows]],
                    cols.padded(rows))
    views = cols.views()
    for row, got in zip(rows.tolist(), batch.tolist()):
        v = views[row]
        want = control_lists(eng.cfg, rules[v.id].tolist(), int(spin[v.id]), v.vel, v.goal,
                             v.robot_rel, v.robot_id, v.robot_spin, v.obstacle_rel,
                             v.obstacle_radius, bool(v.flags & FLAG_ACTIVE))
        assert got == want, v.id


def test_the_finiteness_rule_holds_robot_by_robot():
    """Large values in two robots' lists are each finite as their own messages would be:
    the bundle is not refused for a sum across robots."""
    _, eng, p, flags = _state("field", {}, ticks=5)
    ids = [0, 1]
    p.robot_id[0, :2], p.robot_id[1, :2] = [5, 6], [5, 6]
    p.robot_id[0, 2:], p.robot_id[1, 2:] = -1, -1
    p.robot_rel[0, :2], p.robot_rel[1, :2] = [[1e308, 0.0], [0.0, 1.0]], [[1e308, 0.0], [0, 1]]
    data = encode_perceptions_columnar("r", 3, "h0-9", eng.N, p, flags, ids, {})
    _, cols = decode_perceptions_columnar(data, "r", "h0-9")
    own = [read_perception(m, "r", k) for k, m in
           zip(ids, encode_perceptions("r", 3, eng.N, p, flags, ids, {}))]
    assert [_plain(v) for v in cols.views()] == [_plain(v) for v in own]
    p.robot_rel[1, :2] = [[1e308, 0.0], [1e308, 1.0]]  # one robot's own sum overflows
    with pytest.raises(ProtocolError, match="non-finite rrel"):
        read_perception(encode_perceptions("r", 3, eng.N, p, flags, [1], {})[0], "r", 1)
    with pytest.raises(ProtocolError, match="non-finite rrel"):
        decode_perceptions_columnar(encode_perceptions_columnar(
            "r", 3, "h0-9", eng.N, p, flags, ids, {}), "r", "h0-9")
