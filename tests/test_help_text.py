"""Help and docs speak of the project: each default said once, no issue numbers."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from daedalus.cli.main import build_parser

ROOT = Path(__file__).resolve().parents[1]
ISSUE = re.compile(r"\bissues? \d+\b|\(issue\b", re.I)


def _parsers(p: argparse.ArgumentParser, name: str = "daedalus"):
    yield name, p
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                yield from _parsers(sub, f"{name} {sub_name}")


def test_every_help_says_each_default_once_and_names_no_issue():
    for name, p in _parsers(build_parser()):
        text = " ".join(p.format_help().split())
        assert not re.search(r"\(default[^)]*\)\s*\(default", text), name
        assert "(default: None)" not in text, name
        assert not ISSUE.search(text), name


def test_docs_and_shipped_files_name_no_issue():
    files = [ROOT / "README.md", *(ROOT / "docs").glob("*.md"),
             *(ROOT / "world" / "scenarios").glob("*.toml"), *(ROOT / "examples").glob("*.py")]
    for f in files:
        for line in f.read_text().splitlines():
            if ISSUE.search(line) and "github.com" not in line:
                raise AssertionError(f"{f.name}: {line.strip()}")


def test_every_single_robot_count_is_the_shared_option():
    """``--robots N`` is declared once (``daedalus.cli.common.add_robots_option``) for every
    command that takes one count; the lists of counts (bench, offline grid) differ."""
    from daedalus.cli.common import positive_int

    seen = []
    for name, p in _parsers(build_parser()):
        for action in p._actions:
            if "--robots" in action.option_strings and action.type is positive_int:
                seen.append(name)
                assert action.help.startswith("robots (default: "), (name, action.help)
    assert len(seen) >= 5, seen


def test_the_options_map_to_the_scenario_knobs_in_one_place():
    from daedalus.cli.common import scenario_overrides

    args = argparse.Namespace(robots=12, obstacles=0, steps=None, seed=3, law="lj")
    assert scenario_overrides(args) == {"robots_count": 12, "obstacles_count": 0,
                                        "world_seed": 3, "controller_law": "lj"}
    assert scenario_overrides(args, ("robots",)) == {"robots_count": 12}
