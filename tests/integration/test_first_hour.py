"""docs/first-hour.md's commands, run as printed (RUN and PORT filled in) by the walk that
``daedalus bench first-hour`` times: what the page says each prints is what it prints."""

from __future__ import annotations

import pytest
import tomllib

from daedalus.bench.first_hour import PAGE, page_commands, walk

pytestmark = pytest.mark.integration


def test_the_page_lists_the_commands_the_walk_runs():
    cmds = page_commands()
    assert [c.split()[1] for c in cmds if c.startswith("daedalus ")] == [
        "run", "world", "launch", "observe", "command", "emulate", "experiment", "report"]
    pip = [c for c in cmds if c.startswith("pip ")]
    assert pip == ["pip install -e '.[hw]'"]
    extras = tomllib.loads((PAGE.parents[1] / "pyproject.toml").read_text())["project"]
    hw = " ".join(extras["optional-dependencies"]["hw"])
    assert "pyserial" in hw and "smbus2" in hw
    assert "<!-- tables:begin first-hour -->" in PAGE.read_text()


def _printed(steps: list[dict], verb: str) -> tuple[str, str]:
    step = next(s for s in steps if s["command"].split()[1] == verb)
    return "\n".join(step["stdout"]), "\n".join(step["stderr"])


@pytest.mark.timeout(900)
def test_the_first_hour_as_printed(tmp_path):
    out = walk(tmp_path, report=lambda s: None)
    steps = out["steps"]
    assert all(s["returncode"] in (0, None) for s in steps), steps
    small_out, small_err = _printed(steps, "run")
    assert "watch it with: daedalus observe --run-dir runs/" in small_err
    assert ("robots that reached each goal in turn" in small_out
            or "no robot reached the first goal" in small_out), small_out
    assert "each agent its own login (usrpwd + ACL)" in small_out
    seen, _ = _printed(steps, "observe")
    assert "survivors per goal" in seen and "[" not in seen
    hint, _ = _printed(steps, "emulate")
    assert "--credentials RUN/credentials" in hint, hint
    launched, _ = _printed(steps, "launch")  # a background command: both streams in one
    assert "agent logs in RUN/agents" in launched, launched
    assert (tmp_path / "run" / "agents" / "agent-0.log").exists()
    exp_out, exp_err = _printed(steps, "experiment")
    assert "robots surviving to each goal" in exp_out and "paired at goal 5" in exp_out
    assert "left" in exp_err
    movie_out, _ = _printed(steps, "report")
    assert "movie: RUN/movie.gif" in movie_out
    assert (tmp_path / "run" / "movie.gif").stat().st_size > 0
    assert "../movie.gif" in (tmp_path / "run" / "report" / "report.md").read_text()
