"""Authentication, access control and TLS over real Zenoh sessions on loopback.

Every router here is configured from the shipped files (deploy/zenoh/*.json5 and
deploy/make_acl.py), listens on a free port, and every wait is bounded. "Not received"
is checked with a marker, never with a time window: the sender puts the forbidden
message, then an allowed one on the same session; both take the same links in order
(Zenoh routes a put to every matching link before it reads the next message of that
session), so once the marker has arrived the forbidden message has arrived too, or never
will. The check is made at that moment; waiting longer would prove nothing more. The
control test (ACL off) checks that ordering premise: there the impostor is always in
before the marker.
"""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from agents.protocol import keys
from tests.integration.harness import free_port, port_open, stop_all, wait_until, world_account

pytestmark = pytest.mark.integration
zenoh = pytest.importorskip("zenoh")

ROOT = Path(__file__).resolve().parents[2]
DEPLOY = ROOT / "deploy"
RUN = "sec"
ARRIVE = 30.0  # s: generous bound on a message that must arrive (a loaded machine is slow)


def _load_make_acl():
    spec = importlib.util.spec_from_file_location("make_acl", DEPLOY / "make_acl.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


make_acl = _load_make_acl()

USERS = {"world": "w-secret", "observer": "o-secret", "operator": "op-secret",
         "host-b": "hb-secret", "agent-0": "a0-secret", "agent-1": "a1-secret",
         "agent-2": "a2-secret", "host-h0-1": "h01-secret", "host-h2-3": "h23-secret"}


# ------------------------------------------------------------------ helpers
def zcfg(mode: str, *, listen=(), connect=(), user=None, password=None, dictionary=None,
         tls=None, acl=None):
    """A Zenoh config built key by key (Zenoh rejects unknown keys)."""
    c = zenoh.Config()
    c.insert_json5("mode", json.dumps(mode))
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("scouting/gossip/enabled", "false")
    c.insert_json5("listen/endpoints", json.dumps(list(listen)))
    c.insert_json5("connect/endpoints", json.dumps(list(connect)))
    c.insert_json5("transport/link/tx/lease", "2000")
    usrpwd = {}
    if user is not None:
        usrpwd.update(user=user, password=password)
    if dictionary is not None:
        usrpwd["dictionary_file"] = str(dictionary)
    if usrpwd:
        c.insert_json5("transport/auth/usrpwd", json.dumps(usrpwd))
    if tls:
        c.insert_json5("transport/link/tls", json.dumps(tls))
    if acl is not None:
        c.insert_json5("access_control", json.dumps(acl))
    return c


def client(ep: str, user: str | None = None, **kw):
    return zenoh.open(zcfg("client", connect=[ep], user=user,
                           password=USERS.get(user) if user else None, **kw))


class Inbox:
    """A subscriber callback that records (key, payload) and lets tests wait on it."""

    def __init__(self):
        self.items: list[tuple[str, bytes]] = []
        self.cond = threading.Condition()

    def __call__(self, sample) -> None:
        item = (str(sample.key_expr), sample.payload.to_bytes())
        with self.cond:
            self.items.append(item)
            self.cond.notify_all()

    def payloads(self) -> list[bytes]:
        with self.cond:
            return [p for _, p in self.items]

    def wait_for(self, payload: bytes, timeout: float) -> bool:
        with self.cond:
            return self.cond.wait_for(lambda: payload in [p for _, p in self.items], timeout)

    def wait_key(self, key: str, timeout: float) -> bool:
        with self.cond:
            return self.cond.wait_for(lambda: key in [k for k, _ in self.items], timeout)


def assert_dropped(inbox: Inbox, forbidden: bytes, marker: bytes, what: str,
                   seen: Inbox | None = None) -> None:
    """The marker (sent after ``forbidden``, same session) arrived at ``seen`` (default
    ``inbox``), so ``forbidden`` would be in ``inbox`` by now if it had got through."""
    assert (seen or inbox).wait_for(marker, ARRIVE), f"the marker after {what} never arrived"
    assert forbidden not in inbox.payloads(), f"{what} got through: {inbox.items}"


def write_passwords(path: Path) -> Path:
    path.write_text("".join(f"{u}:{p}\n" for u, p in USERS.items()))
    path.chmod(0o600)
    return path


@pytest.fixture
def stack():
    with contextlib.ExitStack() as es:
        yield es


def _closing(es: contextlib.ExitStack, session):
    es.callback(session.close)
    return session


@pytest.fixture
def acl_router(tmp_path, stack):
    """A router with usrpwd and the generated ACL for run RUN, agents 0-2."""
    ep = f"tcp/127.0.0.1:{free_port()}"
    acl = make_acl.access_control(RUN, [0, 1, 2])
    router = _closing(stack, zenoh.open(zcfg(
        "router", listen=[ep], dictionary=write_passwords(tmp_path / "passwords"), acl=acl)))
    return ep, router


def _session(stack, ep, user, **kw):
    return _closing(stack, client(ep, user, **kw))


# ------------------------------------------------------------------ (a) credentials
def test_wrong_credentials_are_refused_when_the_session_opens(acl_router, stack):
    ep, _router = acl_router
    for user, password in [("agent-1", "wrong"), ("agent-1", ""), ("nobody", "x"),
                           ("agent-1", USERS["agent-2"])]:
        with pytest.raises(zenoh.ZError):
            zenoh.open(zcfg("client", connect=[ep], user=user, password=password)).close()
    with pytest.raises(zenoh.ZError):  # no credentials at all
        zenoh.open(zcfg("client", connect=[ep])).close()
    ok = _session(stack, ep, "agent-1")
    assert str(ok.info.zid())


# ------------------------------------------------------------------ (b) impostor agent
def _world_view(stack, ep, world_session=None):
    """A 'world' client subscribed as the world subscribes (agent/*/action, commands)."""
    world = world_session or _session(stack, ep, "world")
    actions, commands = Inbox(), Inbox()
    for key, box in [(keys.all_actions(RUN), actions), (keys.all_poses(RUN), actions),
                     (keys.all_commands(RUN), commands)]:
        stack.callback(world.declare_subscriber(key, box).undeclare)
    return world, actions, commands


def _publisher(stack, session, key):
    pub = session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)
    stack.callback(pub.undeclare)
    return pub


def _wait_matching(pub, timeout: float = ARRIVE) -> None:
    """Until the publisher knows of a subscriber (Zenoh filters writes on the client)."""
    wait_until(lambda: pub.matching_status.matching, timeout, "a matching subscriber")


def test_an_agent_cannot_put_on_another_agents_key(acl_router, stack):
    ep, _router = acl_router
    _world, actions, _ = _world_view(stack, ep)
    a1, a2 = _session(stack, ep, "agent-1"), _session(stack, ep, "agent-2")
    own1 = _publisher(stack, a1, keys.action(RUN, 1))
    own2 = _publisher(stack, a2, keys.action(RUN, 2))
    fake2 = _publisher(stack, a1, keys.action(RUN, 2))  # agent-1 pretending to be agent 2
    for pub in (own1, own2, fake2):
        _wait_matching(pub)
    own2.put(b"agent-2 own action")
    assert actions.wait_for(b"agent-2 own action", ARRIVE)
    fake2.put(b"impostor action")
    own1.put(b"agent-1 own action")  # the marker: same session, after the impostor's put
    assert_dropped(actions, b"impostor action", b"agent-1 own action", "agent-1 on agent 2's key")
    assert (keys.action(RUN, 1), b"agent-1 own action") in actions.items
    assert (keys.action(RUN, 2), b"agent-2 own action") in actions.items
    # the same for poses (hardware bodies): its own yes, another's no
    fake_pose, own_pose = (_publisher(stack, a1, keys.pose(RUN, k)) for k in (2, 1))
    _wait_matching(fake_pose)
    _wait_matching(own_pose)
    fake_pose.put(b"impostor pose")
    own_pose.put(b"agent-1 own pose")
    assert_dropped(actions, b"impostor pose", b"agent-1 own pose", "agent-1 on agent 2's pose")


def test_the_same_impostor_gets_through_without_access_control(tmp_path, stack):
    """Control: the check above detects something (ACL off: the impostor's put arrives)."""
    ep = f"tcp/127.0.0.1:{free_port()}"
    acl = make_acl.access_control(RUN, [1, 2])
    acl["enabled"] = False
    _closing(stack, zenoh.open(zcfg("router", listen=[ep], acl=acl,
                                    dictionary=write_passwords(tmp_path / "pw"))))
    _world, actions, _ = _world_view(stack, ep)
    a1 = _session(stack, ep, "agent-1")
    fake2 = _publisher(stack, a1, keys.action(RUN, 2))
    _wait_matching(fake2)
    own1 = _publisher(stack, a1, keys.action(RUN, 1))
    _wait_matching(own1)
    fake2.put(b"impostor action")
    own1.put(b"agent-1 own action")
    assert actions.wait_for(b"agent-1 own action", ARRIVE)
    # The premise of every "not received" check: what was put first is already in.
    assert b"impostor action" in actions.payloads(), "the impostor was not in before the marker"
    assert actions.payloads().index(b"impostor action") < actions.payloads().index(
        b"agent-1 own action")


def test_an_agent_sees_only_its_own_perception_and_cannot_fake_liveliness(acl_router, stack):
    ep, router = acl_router  # the router's own session plays the embedded world here
    a1, a2 = _session(stack, ep, "agent-1"), _session(stack, ep, "agent-2")
    mine, stolen, wide, theirs = Inbox(), Inbox(), Inbox(), Inbox()
    for s, key, box in [(a1, keys.perception(RUN, 1), mine), (a1, keys.perception(RUN, 2), stolen),
                        (a1, f"daedalus/{RUN}/**", wide), (a2, keys.perception(RUN, 2), theirs)]:
        stack.callback(s.declare_subscriber(key, box).undeclare)
    alive = Inbox()
    stack.callback(router.liveliness().declare_subscriber(keys.alive_role(RUN, "agent"),
                                                          alive).undeclare)
    # a forged token, then agent-1's own one (the marker)
    stack.callback(a1.liveliness().declare_token(keys.alive(RUN, "agent", 2)).undeclare)
    stack.callback(a1.liveliness().declare_token(keys.alive(RUN, "agent", 1)).undeclare)
    p1 = _publisher(stack, router, keys.perception(RUN, 1))
    p2 = _publisher(stack, router, keys.perception(RUN, 2))
    _wait_matching(p1)
    _wait_matching(p2)
    p2.put(b"perception 2")
    assert theirs.wait_for(b"perception 2", ARRIVE)  # routed: to agent-1 too, if it leaked
    p1.put(b"perception 1")  # to agent-1's session, after perception 2
    assert_dropped(stolen, b"perception 2", b"perception 1", "agent 2's perception", seen=mine)
    assert b"perception 2" not in wide.payloads(), "a wildcard subscription leaked"
    # the tokens were declared forged first, own second, on one session
    assert alive.wait_key(keys.alive(RUN, "agent", 1), ARRIVE), "agent-1's own token"
    assert keys.alive(RUN, "agent", 2) not in [k for k, _ in alive.items], "a forged token"


def test_an_agent_can_ask_to_join_only_as_itself(acl_router, stack):
    """Joining is per id (world/join/<K>): the ACL lets agent-1 ask only on join/1, so it
    cannot join as robot 2; the world also refuses a request whose id is not its key's."""
    ep, router = acl_router
    asked = []

    def on_join(query):
        asked.append(str(query.key_expr))
        query.reply(query.key_expr, b"welcome")

    stack.callback(router.declare_queryable(keys.all_joins(RUN), on_join).undeclare)
    a1 = _session(stack, ep, "agent-1")
    own = [r.ok.payload.to_bytes() for r in a1.get(keys.join(RUN, 1), timeout=5.0)
           if r.ok is not None]
    assert own == [b"welcome"]
    other = [r for r in a1.get(keys.join(RUN, 2), timeout=2.0) if r.ok is not None]
    assert other == [] and asked == [keys.join(RUN, 1)], "agent-1 asked on robot 2's key"
    # ... and the observer may not even ask to join
    ob = _session(stack, ep, "observer")
    assert [r for r in ob.get(keys.join(RUN, 0), timeout=2.0) if r.ok is not None] == []


# ------------------------------------------------------------------ (c) commands
def test_the_operator_can_command_an_agent_or_observer_cannot(acl_router, stack):
    ep, router = acl_router
    stack.callback(router.declare_queryable(
        keys.info(RUN), lambda q: q.reply(q.key_expr, b"info")).undeclare)
    _world, actions, commands = _world_view(stack, ep)
    op, a1, ob = (_session(stack, ep, u) for u in ("operator", "agent-1", "observer"))
    a1_action = _publisher(stack, a1, keys.action(RUN, 1))
    _wait_matching(a1_action)
    a1.put(keys.command(RUN, "abort"), b"agent abort")
    a1_action.put(b"agent marker")  # the world has the agent's later message ...
    assert_dropped(commands, b"agent abort", b"agent marker", "an agent's command", seen=actions)
    ob.put(keys.command(RUN, "abort"), b"observer abort")
    # The observer has nothing it may put, so its marker is a query: once the router has
    # answered it, it has routed the put before it; the operator's command comes after.
    assert [r.ok.payload.to_bytes() for r in ob.get(keys.info(RUN), timeout=ARRIVE)
            if r.ok is not None] == [b"info"]
    op_pub = _publisher(stack, op, keys.command(RUN, "pause"))
    _wait_matching(op_pub)
    op_pub.put(b"operator pause")  # the allowed command, after the observer's
    assert_dropped(commands, b"observer abort", b"operator pause", "an observer's command")
    assert b"agent abort" not in commands.payloads()


def test_the_observer_reads_telemetry_and_nothing_else(acl_router, stack):
    ep, router = acl_router
    ob = _session(stack, ep, "observer")
    tele, actions = Inbox(), Inbox()
    stack.callback(ob.declare_subscriber(keys.all_telemetry(RUN), tele).undeclare)
    stack.callback(ob.declare_subscriber(keys.all_actions(RUN), actions).undeclare)
    stack.callback(router.declare_queryable(
        keys.info(RUN), lambda q: q.reply(q.key_expr, b"info")).undeclare)
    _world, world_actions, _ = _world_view(stack, ep)
    a1 = _session(stack, ep, "agent-1")
    a1_pub = _publisher(stack, a1, keys.action(RUN, 1))
    _wait_matching(a1_pub)
    a1_pub.put(b"action 1")
    assert world_actions.wait_for(b"action 1", ARRIVE)  # routed: to the observer too, if leaked
    tpub = _publisher(stack, router, keys.telemetry(RUN, "world"))
    _wait_matching(tpub)
    tpub.put(b"telemetry")  # to the observer's session, after the action was routed
    assert_dropped(actions, b"action 1", b"telemetry", "an agent's action", seen=tele)
    assert [r.ok.payload.to_bytes() for r in ob.get(keys.info(RUN), timeout=5.0)
            if r.ok is not None] == [b"info"]


# ------------------------------------------------------------------ (d) TLS
def _openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True, timeout=60)


def make_pki(d: Path, names_with_san: dict[str, str | None], ca: str = "ca") -> Path:
    """A CA (``ca.pem``) and one EC key + certificate per name (CN = name; SAN if given),
    with the openssl CLI (the ``cryptography`` package is not a dependency)."""
    d.mkdir(parents=True, exist_ok=True)
    _openssl("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
             "-nodes", "-keyout", f"{ca}.key", "-out", f"{ca}.pem", "-days", "2",
             "-subj", f"/CN=daedalus test {ca}", "-addext", "basicConstraints=critical,CA:TRUE",
             "-addext", "keyUsage=critical,keyCertSign,cRLSign", cwd=d)
    for name, san in names_with_san.items():
        _openssl("req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
                 "-keyout", f"{name}.key", "-out", f"{name}.csr", "-subj", f"/CN={name}", cwd=d)
        ext = ("basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature,keyEncipherment\n"
               "extendedKeyUsage=serverAuth,clientAuth\n")
        ext += f"subjectAltName={san}\n" if san else ""
        (d / f"{name}.ext").write_text(ext)
        _openssl("x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem", "-CAkey", f"{ca}.key",
                 "-CAcreateserial", "-out", f"{name}.pem", "-days", "2", "-extfile",
                 f"{name}.ext", cwd=d)
    return d


@pytest.fixture(scope="module")
def pki(tmp_path_factory):
    if shutil.which("openssl") is None:
        pytest.skip("no openssl CLI to make test certificates")
    d = tmp_path_factory.mktemp("pki")
    make_pki(d, {"world-router": "IP:127.0.0.1", "host-b": "IP:127.0.0.1", "agent-1": None,
                 "world": None})
    make_pki(d / "rogue", {"agent-1": None}, ca="rogue-ca")
    return d


def _listen_tls(d: Path, name: str, mtls: bool) -> dict:
    return {"root_ca_certificate": str(d / "ca.pem"), "listen_private_key": str(d / f"{name}.key"),
            "listen_certificate": str(d / f"{name}.pem"), "enable_mtls": mtls}


def _connect_tls(ca: Path | None, cert: Path | None = None) -> dict:
    out = {}
    if ca is not None:
        out["root_ca_certificate"] = str(ca)
    if cert is not None:  # presenting a certificate needs enable_mtls on the client too
        out.update(connect_private_key=str(cert.with_suffix(".key")),
                   connect_certificate=str(cert), enable_mtls=True)
    return out


def _exchange(stack, router, session) -> None:
    """One message each way between the router's session and a client."""
    up, down = Inbox(), Inbox()
    stack.callback(router.declare_subscriber("daedalus/tls/up", up).undeclare)
    stack.callback(session.declare_subscriber("daedalus/tls/down", down).undeclare)
    pub_up = _publisher(stack, session, "daedalus/tls/up")
    pub_down = _publisher(stack, router, "daedalus/tls/down")
    _wait_matching(pub_up)
    _wait_matching(pub_down)
    pub_up.put(b"hello router")
    pub_down.put(b"hello client")
    assert up.wait_for(b"hello router", ARRIVE) and down.wait_for(b"hello client", ARRIVE)


def test_tls_client_with_the_ca_talks_and_one_without_is_refused(pki, stack):
    ep = f"tls/127.0.0.1:{free_port()}"
    router = _closing(stack, zenoh.open(zcfg("router", listen=[ep],
                                             tls=_listen_tls(pki, "world-router", False))))
    good = _closing(stack, zenoh.open(zcfg("client", connect=[ep],
                                           tls=_connect_tls(pki / "ca.pem"))))
    _exchange(stack, router, good)
    for tls in (None, _connect_tls(pki / "rogue" / "rogue-ca.pem")):  # system roots; wrong CA
        with pytest.raises(zenoh.ZError):
            zenoh.open(zcfg("client", connect=[ep], tls=tls)).close()
    with pytest.raises(zenoh.ZError):  # plain TCP to a TLS port
        zenoh.open(zcfg("client", connect=[ep.replace("tls/", "tcp/")])).close()


def test_mutual_tls_and_access_control_by_certificate_name(pki, stack):
    ep = f"tls/127.0.0.1:{free_port()}"
    acl = make_acl.access_control(RUN, [1, 2], by="cert")
    router = _closing(stack, zenoh.open(zcfg("router", listen=[ep], acl=acl,
                                             tls=_listen_tls(pki, "world-router", True))))
    ca = pki / "ca.pem"
    for tls in (_connect_tls(ca), _connect_tls(ca, pki / "rogue" / "agent-1.pem")):
        with pytest.raises(zenoh.ZError):  # no client certificate; one from another CA
            zenoh.open(zcfg("client", connect=[ep], tls=tls)).close()
    a1 = _closing(stack, zenoh.open(zcfg("client", connect=[ep],
                                         tls=_connect_tls(ca, pki / "agent-1.pem"))))
    actions = Inbox()
    stack.callback(router.declare_subscriber(keys.all_actions(RUN), actions).undeclare)
    own, fake = (_publisher(stack, a1, keys.action(RUN, k)) for k in (1, 2))
    _wait_matching(own)
    _wait_matching(fake)
    fake.put(b"impostor")
    own.put(b"own")
    assert_dropped(actions, b"impostor", b"own", "CN agent-1 on agent 2's key")


# ------------------------------------------------------------------ multi-host chain
def deployed_router_config(tmp_path: Path, run: str = "t", agents: int = 2,
                           extra: tuple[str, ...] = ()) -> Path:
    """The shipped router config with this test's password file and the ACL that
    deploy/make_acl.py generates for ``agents`` agents of ``run``: tmp_path/router.json5."""
    pw = write_passwords(tmp_path / "passwords")
    tpl = render(DEPLOY / "zenoh" / "router.json5", tmp_path / "tpl.json5",
                 {"/etc/daedalus/passwords": str(pw)})
    out = tmp_path / "router.json5"
    assert make_acl.main(["--run", run, "--agents", str(agents), *extra, "--template",
                          str(tpl), "--out", str(out)]) == 0
    return out


def render(template: Path, out: Path, subs: dict[str, str]) -> Path:
    text = template.read_text()
    for old, new in subs.items():
        assert old in text, f"{template.name} no longer contains {old!r}"
        text = text.replace(old, new)
    out.write_text(text)
    return out


def test_host_router_linked_to_the_world_router_over_mutual_tls(pki, tmp_path, stack):
    """deploy/docs/deploy.md's layout: agents -> host router (per-agent ACL) -> mTLS ->
    the world's router (ACL for the host as a whole); the host router is
    deploy/zenoh_router.py running deploy/zenoh/host-router.json5."""
    pa_tcp, pa_tls, pb = free_port(), free_port(), free_port()
    pw = write_passwords(tmp_path / "passwords")
    common = {"/etc/daedalus/pki/": f"{pki}/", "/etc/daedalus/passwords": str(pw)}
    a_cfg = render(DEPLOY / "zenoh" / "router.json5", tmp_path / "a-tpl.json5", {
        **common, '"tcp/127.0.0.1:7447"': f'"tcp/127.0.0.1:{pa_tcp}"',
        '"tls/ROUTER_IP:7447"': f'"tls/127.0.0.1:{pa_tls}"'})
    assert make_acl.main(["--run", RUN, "--router", "host-b=1-2", "--router-by", "both",
                          "--template",
                          str(a_cfg), "--out", str(tmp_path / "a.json5")]) == 0
    b_cfg = render(DEPLOY / "zenoh" / "host-router.json5", tmp_path / "b-tpl.json5", {
        **common, '"tcp/127.0.0.1:7447"': f'"tcp/127.0.0.1:{pb}"',
        '"tls/ROUTER_IP:7447"': f'"tls/127.0.0.1:{pa_tls}"'})
    assert make_acl.main(["--run", RUN, "--agents", "1-2", "--upstream", "world-router",
                          "--template", str(b_cfg), "--out", str(tmp_path / "b.json5")]) == 0
    world = _closing(stack, zenoh.open(zenoh.Config.from_file(str(tmp_path / "a.json5"))))
    env = {**os.environ, "DAEDALUS_ZENOH_PASSWORD": USERS["host-b"]}  # not the file's SET-ME
    host = subprocess.Popen([sys.executable, str(DEPLOY / "zenoh_router.py"),
                             str(tmp_path / "b.json5")], env=env, stderr=subprocess.PIPE,
                            text=True)

    def stop_host():
        host.send_signal(signal.SIGTERM)
        try:
            host.wait(timeout=10)
        except subprocess.TimeoutExpired:
            host.kill()
            host.wait(timeout=10)

    stack.callback(stop_host)
    wait_until(lambda: list(world.info.routers_zid()) or host.poll() is not None, 30,
               "the host router's link")
    assert host.poll() is None, host.stderr.read()
    assert port_open(pb)
    _w, actions, _ = _world_view(stack, None, world_session=world)
    stack.callback(world.declare_queryable(
        keys.all_joins(RUN), lambda q: q.reply(q.key_expr, b"welcome")).undeclare)
    b_ep = f"tcp/127.0.0.1:{pb}"
    a1 = _session(stack, b_ep, "agent-1")
    perception = Inbox()
    stack.callback(a1.declare_subscriber(keys.perception(RUN, 1), perception).undeclare)
    own, fake = (_publisher(stack, a1, keys.action(RUN, k)) for k in (1, 2))
    _wait_matching(own, 20.0)
    _wait_matching(fake, 20.0)
    # Matching is known at the host router before the route through the world's router
    # may carry a put (a busy machine shows it): the pair is sent again until the marker
    # arrives; each impostor put still precedes its marker on the same session.
    for _ in range(int(ARRIVE)):
        fake.put(b"impostor via host")
        own.put(b"own via host")
        if actions.wait_for(b"own via host", 1.0):
            break
    assert_dropped(actions, b"impostor via host", b"own via host", "agent-1 via the host router")
    p1 = _publisher(stack, world, keys.perception(RUN, 1))
    _wait_matching(p1, 20.0)
    for _ in range(int(ARRIVE)):
        p1.put(b"perception via host")
        if perception.wait_for(b"perception via host", 1.0):
            break
    assert perception.wait_for(b"perception via host", ARRIVE)
    assert [r.ok.payload.to_bytes() for r in a1.get(keys.join(RUN, 1), timeout=5.0)
            if r.ok is not None] == [b"welcome"]
    # valid credentials but no client certificate: the world's TLS port stays closed
    with pytest.raises(zenoh.ZError):
        zenoh.open(zcfg("client", connect=[f"tls/127.0.0.1:{pa_tls}"], user="agent-1",
                        password=USERS["agent-1"], tls=_connect_tls(pki / "ca.pem"))).close()


# ------------------------------------------------------------------ daedalus itself
def _daedalus(*args, env=None, **kw):
    return subprocess.Popen([sys.executable, "-m", "daedalus", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def test_daedalus_world_and_agents_with_the_deploy_configs(tmp_path):
    """``daedalus world --zenoh-config router.json5`` (embedded router, generated ACL),
    two ``daedalus agent --user agent-K`` with the password in the environment, a
    read-only observer, a refused impostor command and the operator's stop."""
    port = free_port()
    ep = f"tcp/127.0.0.1:{port}"
    deployed_router_config(tmp_path)
    env = {k: v for k, v in os.environ.items() if k != "DAEDALUS_ZENOH_PASSWORD"}
    world = _daedalus("world", "--scenario", "field", "--robots", "2", "--run", "t",
                      "--listen", ep, "--zenoh-config", str(tmp_path / "router.json5"),
                      "--run-dir", str(tmp_path / "run"), "--steps", "1000000", "--json",
                      "--log-level", "WARNING", env=env)
    procs = [world]
    try:
        wait_until(lambda: port_open(port) or world.poll() is not None, 60, "the world's router")
        assert world.poll() is None, world.communicate(timeout=10)[1]
        for k in (0, 1):
            procs.append(_daedalus("agent", "--id", str(k), "--run", "t", "--connect", ep,
                                   "--zenoh-config", str(DEPLOY / "zenoh" / "agent.json5"),
                                   "--user", f"agent-{k}",
                                   env={**env, "DAEDALUS_ZENOH_PASSWORD": USERS[f"agent-{k}"]}))
        obs = _daedalus("observe", "--connect", ep, "--run", "t", "--no-dashboard", "--json",
                        "--duration", "2", "--zenoh-config",
                        str(DEPLOY / "zenoh" / "observer.json5"), "--user", "observer",
                        env={**env, "DAEDALUS_ZENOH_PASSWORD": USERS["observer"]})
        out, err = obs.communicate(timeout=120)
        assert obs.returncode == 0, out + err
        seen = json.loads(out[out.index("{"):])
        assert seen["frames"] > 0 and seen["tick"] > 0, seen
        fake = _daedalus("command", "stop", "--connect", ep, "--run", "t", "--json", "--timeout",
                         "2", "--user", "agent-0",
                         env={**env, "DAEDALUS_ZENOH_PASSWORD": USERS["agent-0"]})
        out, err = fake.communicate(timeout=60)
        assert fake.returncode == 1 and not json.loads(out)["confirmed"], out + err
        assert world.poll() is None, "an agent's stop command reached the world"
        stop = _daedalus("command", "stop", "--connect", ep, "--run", "t", "--json",
                         "--zenoh-config", str(DEPLOY / "zenoh" / "operator.json5"),
                         "--user", "operator",
                         env={**env, "DAEDALUS_ZENOH_PASSWORD": USERS["operator"]})
        out, err = stop.communicate(timeout=60)
        assert stop.returncode == 0 and json.loads(out)["confirmed"], out + err
        wout, werr = world.communicate(timeout=60)
        assert world.returncode == 0, werr[-3000:]
        summary = json.loads(wout)
        assert summary["joins"] == 2 and summary["world_ticks"] > 0
        assert summary["coasted"] == 0 and summary["invalid_messages"] == 0, (
            summary, world_account(tmp_path / "run", werr))
        from world.record import read

        events = [(e["verb"], e["operator"]) for e in read(tmp_path / "run").events
                  if e["kind"] == "command"]
        assert events == [("stop", "operator")], events
        for a in procs[1:]:
            assert a.wait(timeout=30) == 0, a.communicate(timeout=10)[1][-2000:]
    finally:
        stop_all(procs)


def test_the_shipped_configs_load_and_the_acl_block_is_generated():
    """Every deploy/zenoh/*.json5 is accepted by Zenoh; the shipped ACL blocks are exactly
    what make_acl.py writes (nobody edited them by hand)."""
    for f in sorted((DEPLOY / "zenoh").glob("*.json5")):
        zenoh.Config.from_file(str(f))
    shipped = [("router.json5", make_acl.access_control("demo", range(4))),
               ("host-router.json5", make_acl.access_control(
                   "demo", [30, 31], world=None, observers=(), operators=(),
                   upstream="world-router"))]
    for name, acl in shipped:
        path = DEPLOY / "zenoh" / name
        assert make_acl.fill_template(path.read_text(), acl) == path.read_text(), name
