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
    assert "no stage goal reached" in text and "never at the goal" in text
    assert "connectivity (smallest largest group over the run) 2" in text


def test_survivors_damage_time_to_goal_and_an_open_run():
    text = summary_text({**BASE, "survivors": [54, 50], "damaged_survivors": [2, 0],
                         "time_to_goal": 498, "agents": 60, "security": "open",
                         "stopped_by": "stop"})
    assert "survivors per goal: 54 (2 damaged), 50 (of 60 robots)" in text
    assert "80% at the goal at tick 498" in text and "stopped by the operator" in text
    assert "WARNING: open: any local process can join and command this run" in text
    assert not re.search(r"\[|\]|None", text), text
