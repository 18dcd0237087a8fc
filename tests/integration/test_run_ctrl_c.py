"""``daedalus run`` and a Ctrl-C in its terminal: the signal reaches the whole
foreground process group, yet the run ends cleanly: no agent recorded as dead, every
agent still joined at the end, nothing left running."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import pytest

from tests.integration.harness import recorded_ticks, wait_until

pytestmark = pytest.mark.integration


def test_ctrl_c_to_the_process_group_ends_the_run_without_deaths(tmp_path):
    run_dir = tmp_path / "run"
    p = subprocess.Popen([sys.executable, "-m", "daedalus", "run", "--agents", "40",
                          "--no-dashboard", "--json", "--run-dir", str(run_dir)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)  # its own group, as a shell's job
    try:
        wait_until(lambda: recorded_ticks(run_dir) >= 20 or p.poll() is not None, 120,
                   "20 ticks")
        os.killpg(p.pid, signal.SIGINT)  # what the terminal does on Ctrl-C
        out, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.communicate(timeout=10)
    summary = json.loads(out)
    assert summary["stopped_by"] == "signal", summary
    assert summary["deaths"] == 0 and summary["agents_alive"] == 40, (summary, err[-2000:])
    assert "Traceback" not in err
    left = subprocess.run(["pgrep", "-g", str(p.pid)], capture_output=True, text=True)
    assert left.stdout.strip() == "", "processes of the run left behind"
