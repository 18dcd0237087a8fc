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
