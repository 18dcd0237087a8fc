"""The agents a launcher starts run the launcher's own code, not a checkout of another
version in the folder it was started from (``python -m`` puts that folder first)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from daedalus import launcher
from daedalus.launcher import Launcher, own_code_env, own_daedalus


@pytest.fixture
def decoy(tmp_path):
    """A folder holding a ``daedalus`` package of another version, which says so."""
    pkg = tmp_path / "daedalus"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("raise SystemExit('the decoy daedalus was imported')\n")
    (pkg / "__main__.py").write_text("")
    return tmp_path


def _help(cmd, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([*cmd, "--help"], cwd=cwd, env=own_code_env(dict(os.environ)),
                          capture_output=True, text=True, timeout=60)


def test_plain_python_m_imports_the_working_directory_s_checkout(decoy):
    """What the agents' command guards against (the check below can fail)."""
    out = _help([sys.executable, "-m", "daedalus"], decoy)
    assert out.returncode != 0 and "decoy" in out.stderr


@pytest.mark.parametrize("cmd", [own_daedalus(), [sys.executable, "-c", launcher._WITHOUT_CWD]],
                         ids=["this-python", "python-3.10-form"])
def test_the_agents_command_runs_this_code_from_any_folder(decoy, cmd):
    out = _help(cmd, decoy)
    assert out.returncode == 0, out.stderr
    assert "decoy" not in out.stderr and "usage: daedalus" in out.stdout


def test_the_launcher_starts_agents_with_that_command_and_path():
    la = Launcher([0, 1], "tcp/127.0.0.1:7447", "r")
    own = own_daedalus()
    assert la.command(0)[:len(own)] == own and "agent" in la.command(0)
    env = own_code_env({"PYTHONPATH": "/elsewhere"})
    assert env["PYTHONPATH"].split(os.pathsep) == [str(launcher.CODE_ROOT), "/elsewhere"]


def test_an_installed_package_is_not_put_before_the_standard_library(monkeypatch):
    import sysconfig

    monkeypatch.setattr(launcher, "CODE_ROOT", Path(sysconfig.get_paths()["purelib"]))
    assert own_code_env({"A": "1"}) == {"A": "1"}
