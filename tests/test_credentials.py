"""A run's credentials, its certificates and the registry of live runs (no router)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from daedalus import run_registry
from daedalus.cli.errors import UserError
from daedalus.cli.security_opts import host_groups
from daedalus.security import credentials as cr


def test_fresh_credentials_are_private_random_and_name_every_robot(tmp_path):
    a = cr.create(tmp_path / "a", "r", range(4), listen="tcp/127.0.0.1:7447",
                  groups={"h0-1": [0, 1]})
    b = cr.create(tmp_path / "b", "r", range(4), listen="tcp/127.0.0.1:7447")
    assert set(a.users) == {"world", "observer", "operator", "agent-0", "agent-1", "agent-2",
                            "agent-3", "h0-1"}
    assert len(set(a.users.values())) == len(a.users), "two users share a password"
    assert not set(a.users.values()) & set(b.users.values()), "two runs share a password"
    assert all(len(p) >= 32 for p in a.users.values())
    d = tmp_path / "a" / "credentials"
    assert d.stat().st_mode & 0o777 == 0o700
    assert {f.name for f in d.iterdir()} == {"credentials.json", "passwords", "router.json5"}
    assert all(f.stat().st_mode & 0o777 == 0o600 for f in d.iterdir())
    assert (d / "passwords").read_text().splitlines() == [f"{u}:{p}" for u, p in a.users.items()]
    router = json.loads((d / "router.json5").read_text())
    acl = router["access_control"]
    assert acl["default_permission"] == "deny"
    assert {s["id"] for s in acl["subjects"]} >= {"agent-3", "group-h0-1", "observers"}
    again = cr.load(tmp_path / "a")  # a run directory or its credentials directory
    assert again.users == a.users and again.security == "usrpwd+ACL" and again.ca is None
    assert cr.load(d).groups == {"h0-1": [0, 1]}


def test_a_listener_beyond_loopback_speaks_tls_with_a_certificate_for_its_address(tmp_path):
    from cryptography import x509

    assert cr.secured_endpoint("tcp/127.0.0.1:7447") == "tcp/127.0.0.1:7447"
    assert cr.secured_endpoint("tcp/[::1]:7447") == "tcp/[::1]:7447"
    assert cr.secured_endpoint("tcp/10.0.0.1:7447") == "tls/10.0.0.1:7447"
    assert cr.secured_endpoint("tls/10.0.0.1:7447") == "tls/10.0.0.1:7447"
    c = cr.create(tmp_path, "r", [0], listen="tls/10.0.0.1:7447")
    assert c.security == "usrpwd+ACL+TLS" and c.ca == tmp_path / "credentials" / "ca.pem"
    cert = x509.load_pem_x509_certificate((c.dir / "server.pem").read_bytes())
    ca = x509.load_pem_x509_certificate(c.ca.read_bytes())
    san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert [str(ip) for ip in san.get_values_for_type(x509.IPAddress)] == ["10.0.0.1"]
    cert.verify_directly_issued_by(ca)
    assert not list(c.dir.glob("*ca.key")), "the run's CA key must not be kept"
    tls = json.loads(c.router_config.read_text())["transport"]["link"]["tls"]
    assert tls["listen_certificate"].endswith("server.pem")
    assert c.client_kwargs("agent-0")["tls_ca"] == str(c.ca)
    with pytest.raises(cr.CredentialsError, match="address clients dial"):
        cr.create(tmp_path / "any", "r", [0], listen="tls/0.0.0.0:7447")


def test_an_export_holds_only_what_it_names(tmp_path):
    c = cr.create(tmp_path / "run", "r", range(6), listen="tls/10.0.0.1:7447")
    e = cr.export(c, tmp_path / "b", agents=[4, 5], roles=["observer"])
    assert set(e.users) == {"agent-4", "agent-5", "observer"}
    assert (tmp_path / "b" / "ca.pem").read_bytes() == c.ca.read_bytes()
    assert {f.name for f in (tmp_path / "b").iterdir()} == {"credentials.json", "ca.pem"}
    assert cr.load(tmp_path / "b").endpoint == "tls/10.0.0.1:7447"
    with pytest.raises(cr.CredentialsError, match="no password for 'agent-9'"):
        cr.export(c, tmp_path / "c", agents=[9])
    assert not (tmp_path / "c").exists()


def test_credentials_others_can_read_are_refused_in_one_line(tmp_path):
    c = cr.create(tmp_path, "r", [0], listen="tcp/127.0.0.1:7447")
    os.chmod(c.dir / "credentials.json", 0o640)
    with pytest.raises(cr.CredentialsError, match="readable by others"):
        cr.load(tmp_path)
    with pytest.raises(cr.CredentialsError, match="no such file"):
        cr.load(tmp_path / "nowhere")
    (c.dir / "credentials.json").write_text("{}")
    os.chmod(c.dir / "credentials.json", 0o600)
    with pytest.raises(cr.CredentialsError, match="not a daedalus credentials file"):
        cr.load(tmp_path)
    assert cr.find(tmp_path / "nowhere") is None  # a run that ran open


def test_host_groups_from_the_command_line():
    assert host_groups(["0-2", "b=3-4"]) == {"h0-2": [0, 1, 2], "b": [3, 4]}
    for bad in (["x"], ["a b=1-2"], ["0-1", "h0-1=0-1"]):
        with pytest.raises(UserError):
            host_groups(bad)


def test_the_registry_lists_live_runs_and_forgets_dead_ones(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path))
    entry = run_registry.register("r", tmp_path / "run", "tcp/127.0.0.1:1", "usrpwd+ACL")
    assert entry.stat().st_mode & 0o777 == 0o600
    (got,) = run_registry.live()
    assert (got.run, got.pid, got.security) == ("r", os.getpid(), "usrpwd+ACL")
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    stale = entry.with_name(f"{dead}.json")
    stale.write_text(json.dumps({**json.loads(entry.read_text()), "pid": int(dead)}))
    assert [r.pid for r in run_registry.live()] == [os.getpid()]
    assert not stale.exists(), "a dead world's entry is cleaned up"
    run_registry.unregister(entry)
    assert run_registry.live() == []
