"""A default ``daedalus run`` is secured with no flag: only its owner's processes can
join, watch or command it (real processes, real Zenoh on loopback; CI runs as root, so
"another OS user" is ``nobody`` through ``setpriv``).

Every run here keeps its registry of live runs in its own ``XDG_STATE_HOME``, so that
"your only live run" is this test's run whatever else runs on the machine.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np
import pytest

from agents.protocol import keys
from agents.protocol.messages import ActionMsg, CommandMsg, PoseMsg
from agents.protocol.transport import zenoh_config
from tests.integration.harness import port_open, read_record, stop_all, wait_until

pytestmark = pytest.mark.integration
zenoh = pytest.importorskip("zenoh")
ROOT = Path(__file__).resolve().parents[2]


class Run:
    """``daedalus run`` as a user types it, in a directory other users may traverse
    (so that what keeps them out is the credentials' own mode, not a parent's)."""

    def __init__(self, base: Path, *extra: str, agents: int = 3, ticks: int = 100_000,
                 seed: int = 5):
        self.dir = base / "run"
        self.state = base / "state"
        self.env = {**os.environ, "XDG_STATE_HOME": str(self.state)}
        self.env.pop("DAEDALUS_ZENOH_PASSWORD", None)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "daedalus", "run", "--agents", str(agents), "--seed",
             str(seed), "--max-ticks", str(ticks), "--no-dashboard", "--json", "--run-dir",
             str(self.dir), *extra], cwd=ROOT, env=self.env, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True)

    def started(self) -> dict:
        wait_until(lambda: (self.dir / "config.json").exists() or self.proc.poll() is not None,
                   120, "the run's config")
        assert self.proc.poll() is None, self.proc.communicate(timeout=10)[1][-3000:]
        cfg = json.loads((self.dir / "config.json").read_text())
        port = int(cfg["listen"].rpartition(":")[2])
        wait_until(lambda: port_open(port) or self.proc.poll() is not None, 120, "the router")
        return cfg

    def ticking(self, n: int = 5) -> None:
        def ticks():
            rec = read_record(self.dir)
            return rec is not None and len(rec.ticks) >= n
        wait_until(lambda: ticks() or self.proc.poll() is not None, 180, f"{n} ticks")
        assert self.proc.poll() is None, self.proc.communicate(timeout=10)[1][-3000:]

    def daedalus(self, *args: str, user: str | None = None, timeout: float = 120):
        cmd = [sys.executable, "-m", "daedalus", *args]
        if user:
            cmd = ["setpriv", f"--reuid={user}", f"--regid={user_group(user)}",
                   "--clear-groups", *cmd]
        return subprocess.run(cmd, cwd=ROOT, env=self.env, capture_output=True, text=True,
                              timeout=timeout)

    def finish(self, timeout: float = 240) -> tuple[dict, str]:
        out, err = self.proc.communicate(timeout=timeout)
        assert self.proc.returncode == 0, err[-3000:]
        return json.loads(out), err

    def close(self) -> None:
        stop_all([self.proc])


def user_group(user: str) -> str:
    import grp
    import pwd

    return grp.getgrgid(pwd.getpwnam(user).pw_gid).gr_name


@pytest.fixture
def base():
    d = Path(tempfile.mkdtemp(prefix="daedalus-secure-"))
    d.chmod(0o755)  # traversable by others: only the credentials' own modes keep them out
    yield d
    shutil.rmtree(d, ignore_errors=True)


def _client(endpoint: str, **login):
    return zenoh.open(zenoh_config("client", connect=[endpoint], **login))


def test_another_user_can_neither_read_the_credentials_nor_open_a_session(base):
    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        pytest.skip("needs root and setpriv to act as another OS user")
    r = Run(base)
    try:
        cfg = r.started()
        r.ticking()
        creds = r.dir / "credentials"
        assert (creds.stat().st_mode & 0o777) == 0o700
        assert all((f.stat().st_mode & 0o777) == 0o600 for f in creds.iterdir())
        # nobody reaches the run directory (0755) but not into its credentials
        seen = r.daedalus("credentials", "show", str(r.dir), user="nobody")
        assert seen.returncode == 2 and "permission denied" in seen.stderr, seen.stderr
        assert "Traceback" not in seen.stderr
        cat = subprocess.run(["setpriv", "--reuid=nobody", f"--regid={user_group('nobody')}",
                              "--clear-groups", "cat", str(creds / "credentials.json")],
                             capture_output=True, text=True, timeout=30)
        assert cat.returncode != 0 and cat.stdout == ""
        # ... and with no credentials its observer and its commands are refused
        for args in (["observe", "--connect", cfg["listen"], "--run", cfg["run"],
                      "--no-dashboard", "--duration", "1"],
                     ["command", "stop", "--connect", cfg["listen"], "--run", cfg["run"]]):
            p = r.daedalus(*args, user="nobody")
            lines = p.stderr.strip().splitlines()
            assert p.returncode == 2 and len(lines) == 1, p.stderr
            assert "cannot open a session" in lines[0] and "/root/.cargo" not in lines[0]
        # an outside client of the owner with no credentials, or a wrong password: refused
        for login in ({}, {"user": "agent-0", "password": "not-it"},
                      {"user": "operator", "password": ""}):
            with pytest.raises(zenoh.ZError):
                _client(cfg["listen"], **login).close()
        stop = r.daedalus("command", "stop")  # the owner, no flag
        assert stop.returncode == 0, stop.stderr
        summary, _ = r.finish()
        assert summary["stopped_by"] == "stop" and summary["security"] == "usrpwd+ACL"
    finally:
        r.close()


def test_the_owner_observes_and_stops_a_default_run_with_no_flag(base):
    r = Run(base)
    try:
        r.started()
        r.ticking()
        seen = r.daedalus("observe", "--no-dashboard", "--duration", "2", "--json")
        assert seen.returncode == 0, seen.stderr
        assert json.loads(seen.stdout[seen.stdout.index("{"):])["frames"] > 0
        pause = r.daedalus("command", "pause", "--json")
        assert pause.returncode == 0 and json.loads(pause.stdout)["confirmed"], pause.stderr
        stop = r.daedalus("command", "stop", "--json")
        assert stop.returncode == 0 and json.loads(stop.stdout)["confirmed"], stop.stderr
        summary, err = r.finish()
        assert summary["security"] == "usrpwd+ACL" and summary["stopped_by"] == "stop"
        assert "open:" not in err
    finally:
        r.close()


def test_an_insecure_run_says_so_and_works_as_before(base):
    r = Run(base, "--insecure")
    try:
        cfg = r.started()
        r.ticking()
        assert not (r.dir / "credentials").exists()
        # an outside client with no credentials at all gets in: that is what open means
        _client(cfg["listen"]).close()
        seen = r.daedalus("observe", "--no-dashboard", "--duration", "1", "--json")
        assert seen.returncode == 0, seen.stderr
        stop = r.daedalus("command", "stop", "--json")
        assert stop.returncode == 0 and json.loads(stop.stdout)["confirmed"], stop.stderr
        summary, err = r.finish()
        warning = "open: any local process can join and command this run"
        assert summary["security"] == "open" and warning in err
        assert read_record(r.dir).header["security"] == "open"
    finally:
        r.close()


class Impostor:
    """Logged in with agent-1's credentials, it forges robot 2's action, pose and
    liveliness and the operator's stop over and over, and listens to robot 2's
    perceptions (and its own, the control that it is connected and subscribed)."""

    def __init__(self, endpoint: str, run: str, login: dict):
        self.s = _client(endpoint, **login)
        self.run = run
        self.got = {1: 0, 2: 0}
        self.sent = 0
        self.subs = [self.s.declare_subscriber(keys.perception(run, k),
                                               lambda _s, k=k: self._count(k)) for k in (1, 2)]
        self.token = self.s.liveliness().declare_token(keys.alive(run, "agent", 2))
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._attack, daemon=True)
        self.thread.start()

    def _count(self, k: int) -> None:
        self.got[k] += 1

    def _attack(self) -> None:
        r = self.run
        tick = 0
        while not self.stop.wait(0.005):
            tick += 1
            self.s.put(keys.action(r, 2), ActionMsg(r, tick, 2, [1.0, 1.0]).encode())
            self.s.put(keys.pose(r, 2), PoseMsg(r, tick, 2, np.array([0.0, 0.0]),
                                                np.array([1.0, 1.0])).encode())
            if tick % 50 == 0:
                self.s.put(keys.command(r, "stop"), CommandMsg(r, "stop", "agent-1").encode())
            self.sent += 1

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=10)
        self.token.undeclare()
        for sub in self.subs:
            sub.undeclare()
        self.s.close()


def test_an_impostor_with_agent_1s_credentials_changes_nothing(base):
    """The same seed's run, with and without an impostor that holds agent-1's password:
    the same metrics and poses, and it reads none of robot 2's perceptions."""
    ticks = 400
    (base / "a").mkdir()
    (base / "b").mkdir()
    plain = Run(base / "a", ticks=ticks)
    attacked = Run(base / "b", ticks=ticks)
    impostor = None
    try:
        cfg = attacked.started()
        from daedalus.security.credentials import load

        login = load(attacked.dir / "credentials").client_kwargs("agent-1")
        impostor = Impostor(cfg["listen"], cfg["run"], login)  # before any agent joins
        want, _ = plain.finish()
        got, _ = attacked.finish()
        impostor.close()
        print(f"\nimpostor sent {impostor.sent} forged rounds; perceptions received: robot 1 "
              f"{impostor.got[1]}, robot 2 {impostor.got[2]}")
        assert impostor.sent > 100 and impostor.got[1] > 0, "the attack never ran"
        assert impostor.got[2] == 0, "the impostor read robot 2's perceptions"
        for key in ("world_ticks", "collisions", "connectivity", "reachability",
                    "time_to_goal", "survivors", "deaths", "state", "coasted"):
            assert got[key] == want[key], (key, got[key], want[key])
        assert got["world_ticks"] == ticks and got["deaths"] == 0
        assert np.array_equal(read_record(attacked.dir).positions(),
                              read_record(plain.dir).positions())
    finally:
        if impostor is not None and not impostor.stop.is_set():
            impostor.close()
        plain.close()
        attacked.close()


def test_no_secret_in_argv_logs_or_the_record(base):
    r = Run(base, agents=4, ticks=300)
    try:
        r.started()
        r.ticking()
        secrets_ = json.loads((r.dir / "credentials" / "credentials.json").read_text())["users"]
        cmdlines = {}
        for pid in os.listdir("/proc"):
            if pid.isdigit():
                try:
                    cmdlines[pid] = Path(f"/proc/{pid}/cmdline").read_bytes()
                except OSError:
                    pass
        agents = [c for c in cmdlines.values() if b"daedalus\x00agent" in c]
        assert len(agents) == 4, "the run's agent processes were not all found"
        for pid, line in cmdlines.items():
            for user, pw in secrets_.items():
                assert pw.encode() not in line, f"{user}'s password in the argv of pid {pid}"
        summary, err = r.finish()
        outputs = [err, json.dumps(summary)]
        for f in r.dir.rglob("*"):
            if f.is_file() and "credentials" not in f.parts:
                outputs.append(f.read_bytes().decode("latin-1"))
        for user, pw in secrets_.items():
            assert not any(pw in text for text in outputs), f"{user}'s password in an output"
    finally:
        r.close()


def test_exported_credentials_hold_only_what_one_host_needs(tmp_path):
    from daedalus.security import credentials as cr

    run = cr.create(tmp_path / "run", "x", range(6), listen="tcp/127.0.0.1:7447")
    p = subprocess.run([sys.executable, "-m", "daedalus", "credentials", "export",
                        str(tmp_path / "run"), "--agents", "3-4", "--out",
                        str(tmp_path / "host")], cwd=ROOT, capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0, p.stderr
    got = cr.load(tmp_path / "host")
    assert set(got.users) == {"agent-3", "agent-4"} and got.run == "x"
    assert got.users["agent-3"] == run.users["agent-3"]
    assert (tmp_path / "host").stat().st_mode & 0o777 == 0o700
    assert not (tmp_path / "host" / "router.json5").exists()
    bad = subprocess.run([sys.executable, "-m", "daedalus", "credentials", "export",
                          str(tmp_path / "run"), "--agents", "9", "--out", str(tmp_path / "b")],
                         cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "no password for 'agent-9'" in bad.stderr
    assert not (tmp_path / "b").exists()
    os.chmod(tmp_path / "host" / "credentials.json", 0o644)
    with pytest.raises(cr.CredentialsError, match="readable by others"):
        cr.load(tmp_path / "host")
