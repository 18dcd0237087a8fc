"""The run summary a person reads: words, never Python literals."""

from __future__ import annotations

import re

from daedalus.cli.run import summary_text

BASE = {"state": "ended", "stopped_by": None, "ticks": 100, "run_dir": "runs/x",
        "collisions": 0, "connectivity": 2, "reachability": 0.0, "agents_alive": 4,
        "invalid_messages": 0, "mean_ticks_per_s": 130.3, "agents": 4,
        "security": "usrpwd+ACL"}


def test_a_run_that_reached_no_goal_says_so_in_words():
    text = summary_text({**BASE, "survivors": [], "damaged_survivors": [],
                         "time_to_goal": None})
    assert not re.search(r"\[|\]|None|null", text), text
    assert "no robot reached the first goal (of 4)" in text
    assert "80% of the robots were never at the goal at the same time" in text
    assert "largest connected group was never smaller than 2 robots" in text
    assert "each agent its own login (usrpwd + ACL)" in text


def test_survivors_damage_time_to_goal_and_an_open_run():
    text = summary_text({**BASE, "survivors": [54, 50], "damaged_survivors": [2, 0],
                         "time_to_goal": 498, "agents": 60, "security": "open",
                         "stopped_by": "stop"})
    assert "robots that reached each goal in turn: 54 (2 had collided), 50 (of 60)" in text
    assert "80% of the robots were at the goal together at tick 498" in text
    assert "stopped by the operator" in text
    assert "WARNING: open: any local process can join and command this run" in text
    assert not re.search(r"\[|\]|None", text), text


def test_the_observer_line_has_no_python_literal():
    from types import SimpleNamespace

    import numpy as np

    from daedalus.cli.observe import _line

    frame = SimpleNamespace(joined=np.ones(3, bool), ever_joined=np.ones(3, bool), tick=5,
                            state="running", rate=9.0, rejoins=0, lcc=3, at_goal_pct=0.0,
                            collided=0, survivors=[], invalid={})
    text = _line(SimpleNamespace(run="r", state="running"), frame)
    assert "survivors per goal none yet" in text and "[" not in text
    frame.survivors = [58, 51]
    assert "survivors per goal 58, 51 |" in _line(SimpleNamespace(run="r"), frame)
