"""Hosts (K robots in one process) without the transport: the world takes from a host's
bundle only the actions of robots that joined with that host; the launcher groups ids."""

from __future__ import annotations

import numpy as np
import pytest

from agents import params
from agents.protocol import keys
from agents.protocol.bundle import decode_actions, encode_actions
from agents.protocol.messages import ActionMsg, JoinRequest
from daedalus.launcher import Launcher, chunks, ids_text, parse_ids
from world import scenario
from world.process import World, WorldOptions


def _world(n: int = 6) -> World:
    sc = scenario.load("field", robots_count=n)
    rules = params.load("lj")
    return World(WorldOptions(scenario=sc, run="h", seed=1, listen="tcp/127.0.0.1:1",
                              rules=np.broadcast_to(rules, (n, rules.size)).copy(), expected=n))


def _join(w: World, k: int, host: str | None) -> None:
    reply = w._admit(JoinRequest("h", k, "sim", 100 + k, host=host))
    assert reply.accepted, reply.reason


def _taken(w: World) -> set[int]:
    return set(np.nonzero(w.table.got)[0].tolist())


def test_a_host_bundle_counts_only_its_own_robots():
    w = _world()
    for k in range(6):
        _join(w, k, "ha" if k < 3 else ("hb" if k < 5 else None))
    w.table.begin(np.arange(6))
    act = {k: ActionMsg("h", 0, k, [0.1, 0.0]) for k in range(6)}
    w._on_host_action(keys.host_action("h", "ha"),
                      encode_actions("h", 0, "ha", [act[0], act[3], act[5]]))
    assert _taken(w) == {0}
    assert w.stats.invalid == {"action of a robot this host does not run": 2}
    # a hosted robot's action on its own key is refused too: its host speaks for it
    w._on_action(keys.action("h", 1), act[1].encode())
    assert 1 not in _taken(w) and w.stats.invalid["action on the own key of a hosted robot"] == 1
    # the robot of its own process answers on its own key, the other host in its bundle
    w._on_action(keys.action("h", 5), act[5].encode())
    w._on_host_action(keys.host_action("h", "hb"), encode_actions("h", 0, "hb", [act[3], act[4]]))
    assert _taken(w) == {0, 3, 4, 5}
    assert w.table.cmd[4].tolist() == [0.1, 0.0] and w.table.w[4] == 1000.0


def test_a_columnar_bundle_refuses_bad_rows_and_keeps_the_rest():
    vmax = 1.0
    rows = [ActionMsg("h", 2, 0, [0.5, 0.5], worthiness=5.0, mutation_rate=0.25,
                      rules_version=3, stuck=True,
                      outbox=[{"k": "req", "to": 1, "what": "rr"}]),
            ActionMsg("h", 2, 1, [2.0, 0.0]),  # above vmax
            ActionMsg("h", 2, 2, [float("nan"), 0.0]),
            ActionMsg("h", 2, 3, [0.0, 0.0], mutation_rate=1.5),
            ActionMsg("h", 2, 4, [0.0, 0.0], outbox=[{"k": "nope", "to": 1}])]
    got, refused = decode_actions(encode_actions("h", 2, "ha", rows), "h", "ha", 6, 2, vmax)
    assert [a.id for a in got] == [0]
    a = got[0]
    assert (a.tick, a.command, a.worthiness, a.mutation_rate, a.rules_version, a.stuck) == (
        2, [0.5, 0.5], 5.0, 0.25, 3, True)
    assert a.outbox == [{"k": "req", "to": 1, "what": "rr"}]
    assert [k for k, _ in refused] == [1, 2, 3, 4]
    assert refused[0][1] == "command above vmax" and refused[3][1].startswith("outbox")


def test_a_bundle_on_another_hosts_key_is_refused():
    w = _world()
    _join(w, 0, "ha")
    w.table.begin(np.array([0]))
    data = encode_actions("h", 0, "ha", [ActionMsg("h", 0, 0, [0.0, 0.0])])
    w._on_host_action(keys.host_action("h", "hb"), data)  # the envelope says ha
    assert not _taken(w) and w.stats.invalid == {"host bundle: wrong host": 1}


def test_the_world_sends_each_host_one_bundle(monkeypatch):
    w = _world()
    for k in range(6):
        _join(w, k, "ha" if k % 2 else None)
    sent: dict[str, list] = {}

    class Pub:
        def __init__(self, name):
            self.name = name

        def put(self, data):
            sent.setdefault(self.name, []).append(data)

    w.pubs = {k: Pub(f"own{k}") for k in range(6)}
    monkeypatch.setattr(w, "_host_pub", lambda name: Pub(name))
    from agents.protocol.bundle import decode_perceptions_columnar
    from world.process import _empty_perception

    w._send(0, list(range(6)), _empty_perception(w.N, w.D), np.full(w.N, 1), {})
    assert sorted(sent) == ["ha", "own0", "own2", "own4"] and len(sent["ha"]) == 1
    _, cols = decode_perceptions_columnar(sent["ha"][0], w.run, "ha")
    assert [v.id for v in cols.views()] == [1, 3, 5]


def test_every_bundle_of_a_tick_is_encoded_before_the_first_put(monkeypatch):
    """A put wakes its host, which then takes a share of the cores from the encoding
    still to do (docs/distributed.md, "Ten thousand robots are bound by the two cores")."""
    from world import traffic
    from world.process import _empty_perception

    w = _world(8)
    for k in range(8):
        _join(w, k, f"h{k % 3}" if k else None)
    order: list[str] = []
    encode = traffic.encode_perceptions_columnar

    def encoding(*args, **kw):
        order.append("encode")
        return encode(*args, **kw)

    class Pub:
        def put(self, _data):
            order.append("put")

    monkeypatch.setattr(traffic, "encode_perceptions_columnar", encoding)
    monkeypatch.setattr(w, "_host_pub", lambda name: Pub())
    w.pubs = {0: Pub()}
    w._send(0, list(range(8)), _empty_perception(w.N, w.D), np.full(w.N, 1), {})
    assert order.count("encode") == 3 and order.count("put") == 4
    assert order[:3] == ["encode"] * 3  # every bundle before any put, the own robot's too


@pytest.mark.parametrize("ids, k, want", [([0, 1, 2, 3, 4], 2, [[0, 1], [2, 3], [4]]),
                                          ([5, 9], 10, [[5, 9]])])
def test_launcher_groups(ids, k, want):
    assert chunks(ids, k) == want
    la = Launcher(ids, "tcp/127.0.0.1:1", "h", per_process=k)
    assert [la.groups[g[0]] for g in want] == want
    cmd = la.command(want[0][0])
    assert cmd[cmd.index("--ids") + 1] == ids_text(want[0])
    assert parse_ids(ids_text(want[0])) == want[0]
    assert la.leader[want[-1][-1]] == want[-1][0]


def test_one_robot_per_process_keeps_the_single_agent_command():
    la = Launcher([3, 4], "tcp/127.0.0.1:1", "h")
    assert "--id" in la.command(3) and "--ids" not in la.command(3)


def test_the_tick_gate_waits_for_the_tick_in_flight_then_lets_none_through():
    import threading

    from agents.lifecycle import TickGate

    gate, inside, release, done = TickGate(), threading.Event(), threading.Event(), []

    def tick():
        with gate as open_:
            assert open_
            inside.set()
            assert release.wait(10)  # a put in flight until the test lets it finish
            done.append("tick")

    def close():
        gate.close(timeout=10)
        done.append("closed")

    ticker, closer = threading.Thread(target=tick), threading.Thread(target=close)
    ticker.start()
    assert inside.wait(10)
    closer.start()
    assert done == []  # close() has not returned while the tick is in flight
    release.set()
    ticker.join(10)
    closer.join(10)
    assert done == ["tick", "closed"]
    with gate as open_:
        assert not open_


class _Session:
    """What the world declares, by key (a stand-in for a Zenoh session)."""

    def __init__(self) -> None:
        self.declared: list[str] = []

    def declare_publisher(self, key: str, **_kw):
        self.declared.append(str(key))
        return object()


class _Query:
    def __init__(self, key: str) -> None:
        self.key_expr, self.replies = key, []

    def reply(self, key, data: bytes) -> None:
        self.replies.append(data)

    def drop(self) -> None:
        pass


def test_a_robot_of_its_own_process_gets_its_publisher_at_its_join_and_a_hosted_none():
    """The world declares a robot's perception publisher when the robot joins alone in
    its process (before the reply), never one for a host's robot, and none up front:
    declarations cost more the more a session has (10,000 of them kept a world from
    answering any join for tens of seconds)."""
    w = _world()
    w._session = _Session()
    for k, host in [(0, None), (1, "ha"), (2, "ha"), (3, None)]:
        q = _Query(keys.join("h", k))
        w._on_join(q, JoinRequest("h", k, "sim", 100 + k, host=host).encode())
        assert len(q.replies) == 1
    assert w._session.declared == [keys.perception("h", 0), keys.perception("h", 3)]
    assert sorted(w.pubs) == [0, 3]
