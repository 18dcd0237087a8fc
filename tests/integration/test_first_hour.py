"""docs/first-hour.md's commands, run as printed (RUN and PORT filled in): what the page
says each prints is what it prints."""

from __future__ import annotations

import re
import shlex
import subprocess
from pathlib import Path

import pytest
import tomllib

from tests.integration.harness import free_port, port_open, wait_until
from tests.integration.test_readme_commands import Procs, daedalus

pytestmark = pytest.mark.integration
ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "first-hour.md"


def commands() -> list[str]:
    """Every command line of the page's ``sh`` blocks, in order."""
    blocks = re.findall(r"```sh\n(.*?)```", PAGE.read_text(encoding="utf-8"), re.S)
    return [ln.strip() for b in blocks for ln in b.splitlines() if ln.strip()]


def _argv(cmd: str, run_dir: Path, port: int) -> list[str]:
    toks = [str(run_dir) + t[3:] if t == "RUN" or t.startswith("RUN/") else t
            for t in shlex.split(cmd.replace("PORT", str(port)))]
    assert toks[0] == "daedalus" and not any(re.fullmatch(r"[A-Z]{2,}", t) for t in toks)
    return daedalus() + toks[1:]


def test_the_page_lists_the_commands_this_test_runs():
    cmds = commands()
    assert [c.split()[1] for c in cmds if c.startswith("daedalus ")] == [
        "run", "world", "launch", "observe", "command", "emulate", "experiment", "report"]
    pip = [c for c in cmds if c.startswith("pip ")]
    assert pip == ["pip install -e '.[hw]'"]
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    hw = " ".join(extras["optional-dependencies"]["hw"])
    assert "pyserial" in hw and "smbus2" in hw


@pytest.mark.timeout(600)
def test_the_first_hour_as_printed(tmp_path):
    cmds = {c.split()[1]: c for c in commands() if c.startswith("daedalus ")}
    procs = Procs(tmp_path)
    run_dir, port = procs.run_dir, free_port()
    try:
        small = subprocess.run(_argv(cmds["run"], run_dir, port), cwd=tmp_path, env=procs.env,
                               capture_output=True, text=True, timeout=300)
        assert small.returncode == 0, small.stderr[-2000:]
        assert "watch it with: daedalus observe --run-dir runs/" in small.stderr
        assert "robots that reached each goal in turn" in small.stdout or \
            "no robot reached the first goal" in small.stdout, small.stdout
        assert "each agent its own login (usrpwd + ACL)" in small.stdout

        world = procs.start(_argv(cmds["world"], run_dir, port))
        wait_until(lambda: port_open(port) or world.poll() is not None, 60, "the router")
        assert world.poll() is None, world.communicate(timeout=10)[1]
        launch = procs.start(_argv(cmds["launch"], run_dir, port))
        seen = tmp_path / "observe.out"
        with open(seen, "w") as f:
            observe = procs.start(_argv(cmds["observe"], run_dir, port), stdout=f,
                                  stderr=subprocess.STDOUT)
            wait_until(lambda: re.search(r"tick \d{2,} running", seen.read_text()), 120,
                       "the by-hand run ticking in the observer")
        assert "survivors per goal" in seen.read_text() and "[" not in seen.read_text()

        emulate = procs.start(_argv(cmds["emulate"], run_dir, port))
        first = [emulate.stdout.readline() for _ in range(3)]
        assert any(f"--credentials {run_dir / 'credentials'}" in ln for ln in first), first

        stop = subprocess.run(_argv(cmds["command"], run_dir, port), cwd=tmp_path,
                              env=procs.env, capture_output=True, text=True, timeout=60)
        assert stop.returncode == 0, stop.stdout + stop.stderr
        _, err = world.communicate(timeout=90)
        assert world.returncode == 0, err[-2000:]
        _, lerr = launch.communicate(timeout=60)
        assert f"agent logs in {run_dir / 'agents'}" in lerr, lerr
        assert (run_dir / "agents" / "agent-0.log").exists()
        observe.wait(timeout=60)

        exp = subprocess.run(_argv(cmds["experiment"], run_dir, port), cwd=tmp_path,
                             env=procs.env, capture_output=True, text=True, timeout=300)
        assert exp.returncode == 0, exp.stderr[-2000:]
        assert "robots surviving to each goal" in exp.stdout and "paired at goal 5" in exp.stdout
        assert "left" in exp.stderr

        movie = subprocess.run(_argv(cmds["report"], run_dir, port), cwd=tmp_path,
                               env=procs.env, capture_output=True, text=True, timeout=300)
        assert movie.returncode == 0, movie.stderr[-2000:]
        assert (run_dir / "movie.gif").stat().st_size > 0
    finally:
        procs.close()
