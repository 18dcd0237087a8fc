"""Access control of hosts (K robots in one process): a host's user has its robots'
rights and its own tick bundles, nothing of another host's (real Zenoh, loopback)."""

from __future__ import annotations

import pytest

from agents.protocol import keys
from tests.integration.harness import free_port
from tests.integration.test_security import (  # noqa: F401 (stack: a fixture)
    RUN,
    Inbox,
    _closing,
    _publisher,
    _session,
    _wait_matching,
    assert_dropped,
    make_acl,
    stack,
    write_passwords,
    zcfg,
)

pytestmark = pytest.mark.integration
zenoh = pytest.importorskip("zenoh")


def test_a_host_speaks_and_hears_for_its_own_robots_only(tmp_path, stack):  # noqa: F811
    """A host (``--per-process``: robots 1-2 in one process, user ``host-b``) has the
    union of its robots' rights plus its own tick bundles: it puts on its bundle key
    but not another host's, and receives its perception bundle but not another's."""
    ep = f"tcp/127.0.0.1:{free_port()}"
    acl = make_acl.access_control(RUN, [0], groups={"host-b": [1, 2]})
    _closing(stack, zenoh.open(zcfg("router", listen=[ep], acl=acl,
                                    dictionary=write_passwords(tmp_path / "passwords"))))
    world = _session(stack, ep, "world")
    bundles = Inbox()
    stack.callback(world.declare_subscriber(keys.all_host_actions(RUN), bundles).undeclare)
    host = _session(stack, ep, "host-b")
    own = _publisher(stack, host, keys.host_action(RUN, "host-b"))
    fake = _publisher(stack, host, keys.host_action(RUN, "host-x"))
    for pub in (own, fake):
        _wait_matching(pub)
    fake.put(b"impostor bundle")
    own.put(b"own bundle")
    assert_dropped(bundles, b"impostor bundle", b"own bundle", "host-b on host-x's bundle key")
    # perceptions: its own bundle arrives, another host's never does
    mine, theirs = Inbox(), Inbox()
    stack.callback(host.declare_subscriber(keys.host_perception(RUN, "host-b"), mine).undeclare)
    stack.callback(host.declare_subscriber(keys.host_perception(RUN, "host-x"),
                                           theirs).undeclare)
    to_mine = _publisher(stack, world, keys.host_perception(RUN, "host-b"))
    to_theirs = _publisher(stack, world, keys.host_perception(RUN, "host-x"))
    _wait_matching(to_mine)
    to_theirs.put(b"host-x perceptions")
    to_mine.put(b"host-b perceptions")
    assert_dropped(theirs, b"host-x perceptions", b"host-b perceptions",
                   "host-x's perceptions to host-b", seen=mine)
    # and a host's user still joins only as its own robots
    assert acl["policies"][-1]["subjects"] == ["group-host-b"]
