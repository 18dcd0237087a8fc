"""A pause that pauses: a paused world tells its agents and observers it is alive and
paused, nobody rejoins, nothing coasts or is late after the resume, and the observer
shows ``paused`` with the tick frozen (real processes, real Zenoh)."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from tests.integration.harness import wait_until
from tests.integration.test_distributed import cluster_factory  # noqa: F401 (fixture)

pytestmark = pytest.mark.integration
PAUSE_S = 10.0


def _daedalus(c, *args, **kw):
    return subprocess.Popen([sys.executable, "-m", "daedalus", *args, "--connect", c.endpoint,
                             "--run", c.run, *c.login], env=c.env, text=True, **kw)


def test_a_ten_second_pause_keeps_every_agent_and_every_tick(cluster_factory):  # noqa: F811
    # The world logs at INFO here (the harness's WARNING otherwise): its "joined" lines.
    c = cluster_factory(robots=4, max_ticks=100_000,
                        extra_world=["--steps", "1000000", "--log-level", "INFO"])
    c.start_agents(range(4))
    wait_until(lambda: c.ticks() >= 30, 120, "30 ticks")
    pause = subprocess.run([sys.executable, "-m", "daedalus", "command", "pause", "--connect",
                            c.endpoint, "--run", c.run, "--run-dir", str(c.run_dir)],
                           env=c.env, capture_output=True, text=True, timeout=60)
    assert pause.returncode == 0, pause.stderr
    frozen = c.ticks()
    # The observer watches for the whole pause: its --duration is the pause's length.
    observe = _daedalus(c, "observe", "--no-dashboard", "--duration", f"{PAUSE_S:g}",
                        "--run-dir", str(c.run_dir), stdout=subprocess.PIPE,
                        stderr=subprocess.PIPE)
    out, err = observe.communicate(timeout=60 + PAUSE_S)
    assert observe.returncode == 0, err
    assert c.ticks() == frozen, "the world ticked while paused"
    resume = subprocess.run([sys.executable, "-m", "daedalus", "command", "resume",
                             "--connect", c.endpoint, "--run", c.run, "--run-dir",
                             str(c.run_dir)], env=c.env, capture_output=True, text=True,
                            timeout=60)
    assert resume.returncode == 0, resume.stderr
    wait_until(lambda: c.ticks() >= frozen + 30, 120, "30 ticks after the resume")
    summary = c.stop_world(timeout=120)
    lines = [x for x in out.splitlines() if x.startswith("run ")]
    ticks = {int(m.group(1)) for m in (re.search(r"tick (\d+) paused", x) for x in lines) if m}
    print(f"\npaused at tick {frozen} for {PAUSE_S:.0f} s; observer lines {lines}; joins "
          f"{summary['joins']}, rejoins {summary['rejoins']}, coasted {summary['coasted']}, "
          f"late {summary['late_actions']}")
    assert lines and all(re.match(r"run t(:| tick \d+) paused", x) for x in lines), lines
    assert len(ticks) == 1, f"the tick moved while paused: {ticks}"
    assert summary["joins"] == 4 and summary["rejoins"] == 0, summary
    joined = re.findall(r"agent \d+ joined", (c.logs / "world.log").read_text())
    assert len(joined) == 4, joined
    assert summary["coasted"] == 0 and summary["late_actions"] == 0, summary
    for k in range(4):
        log = (c.logs / f"agent-{k}.log").read_text()
        assert "silent" not in log, log[-1000:]
