"""A newcomer's mistakes get one line naming what was done and what to do, exit 2."""

from __future__ import annotations

import subprocess
import sys

BLOCKED = "import sys; sys.modules[{mod!r}] = None\nfrom daedalus.cli.main import run\n" \
          "sys.argv = ['daedalus', *{argv!r}]\nrun()"


def _without(module: str, argv: list[str]) -> subprocess.CompletedProcess:
    """``daedalus argv`` in a fresh interpreter where ``import module`` fails."""
    return subprocess.run([sys.executable, "-c", BLOCKED.format(mod=module, argv=argv)],
                          capture_output=True, text=True, timeout=60)


def _one_line(proc: subprocess.CompletedProcess) -> str:
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


def test_the_maxelbot_body_without_pyserial_says_how_to_install_it():
    line = _one_line(_without("serial", ["agent", "--id", "7", "--body", "maxelbot",
                                         "--port", "pty:/dev/pts/999"]))
    assert "pyserial" in line and "pip install -e '.[hw]'" in line


def test_an_i2c_body_without_smbus2_says_how_to_install_it():
    line = _one_line(_without("smbus2", ["agent", "--id", "7", "--body", "maxelbot",
                                         "--port", "i2c:/dev/i2c-9?motor=0x10&oam=0x20"]))
    assert "smbus2" in line and ".[hw]" in line


def test_the_emulators_hint_is_the_whole_agent_command(tmp_path, monkeypatch):
    """The printed command joins the run it serves: its credentials, run and endpoint."""
    import json

    from daedalus.cli.emulate import agent_hint

    (tmp_path / "config.json").write_text(json.dumps({"run": "lab", "listen":
                                                      "tcp/127.0.0.1:7500"}))
    hint = agent_hint(7, "/dev/pts/5", str(tmp_path))
    assert hint == (f"daedalus agent --id 7 --body maxelbot --port pty:/dev/pts/5 --run lab "
                    f"--connect tcp/127.0.0.1:7500 --credentials {tmp_path / 'credentials'}")
    from daedalus import run_registry

    monkeypatch.setattr(run_registry, "live", lambda: [])
    assert " --credentials RUN_DIR/credentials (" in agent_hint(7, "/dev/pts/5", None)


def _daedalus(argv: list[str], cwd, env_extra: dict | None = None):
    import os

    env = {**os.environ, **(env_extra or {})}
    return subprocess.run([sys.executable, "-m", "daedalus", *argv], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=60)


MISTAKES = [  # (argv, what the one line must say)
    (["world", "--run-dir", "afile", "--insecure"], "--run-dir afile: a file is there"),
    (["observe"], "no live run on this machine"),
    (["command", "pause"], "no live run on this machine"),
    (["world", "--robots", "-1"], "argument --robots: expected a positive integer, got -1"),
    (["world", "--rate", "-1", "--insecure"], "--rate -1: give ticks per second > 0"),
    (["run", "--deadline", "0"], "--deadline 0: give a number of seconds > 0"),
    (["evolve", "--population", "x"], "(see: daedalus evolve --help)"),
]


def test_each_mistake_is_one_line_and_leaves_nothing_behind(tmp_path):
    import pytest

    (tmp_path / "afile").write_text("")
    state = {"XDG_STATE_HOME": str(tmp_path / "state")}  # no live run of this user
    for argv, says in MISTAKES:
        proc = _daedalus(argv, tmp_path, state)
        line = _one_line(proc)
        assert says in line, (argv, line)
        if not line.startswith("daedalus"):
            pytest.fail(f"{argv}: {line}")
    assert not (tmp_path / "runs").exists(), "a mistake created a run directory"


def test_a_port_in_use_names_the_port_and_what_to_do(tmp_path):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        line = _one_line(_daedalus(["world", "--listen", f"tcp/127.0.0.1:{port}",
                                    "--insecure"], tmp_path))
    assert f"tcp/127.0.0.1:{port} is in use" in line
    assert "pick another port with --listen" in line
