"""Measurement artifacts: the file a measuring command writes, and what it carries.

Every number in README.md and docs/ comes from one of these files (docs/artifacts/ in
the repo), written by the command that measured it. An artifact is one JSON object::

    {"artifact": "bench-engine",            # what was measured (a short kind name)
     "provenance": {"command": "daedalus bench engine --artifact ...",
                    "commit": "d1dd9af...", "dirty": false,
                    "date": "2026-12-16T01:23:45Z", "nproc": 2,
                    "loadavg": [1.2, 0.9, 0.7], "python": "3.11.2",
                    "daedalus": "0.1.0", "seconds": 12.3},
     "raw": {...}}                           # the raw measured values, as measured

``raw`` is what the command returned (its ``--json`` object); ``seconds`` is the wall
time of the whole command. Readers (``daedalus tables``, tests/test_numbers.py) find
every printed number in ``raw``; nothing is ever edited by hand: re-run the command.
"""

from __future__ import annotations

import json
import os
import platform
import shlex
import subprocess
import sys
import time
from pathlib import Path

from agents import __version__

ROOT = Path(__file__).resolve().parents[1]
DIR = ROOT / "docs" / "artifacts"
_T0 = time.monotonic()
_AT_START: dict = {}  # the tree a measurement started from (begin()), if recorded


class ArtifactError(ValueError):
    """An artifact file is missing, unreadable or not an artifact."""


def command_line(argv: list[str] | None = None) -> str:
    """The command as a user would type it: ``daedalus <args>`` for the CLI."""
    argv = list(sys.argv if argv is None else argv)
    head = Path(argv[0]).name if argv else "daedalus"
    if head in ("daedalus", "__main__.py", "main.py") or head.endswith("-m"):
        head = "daedalus"
    return shlex.join([head] + argv[1:])


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                             timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def tree() -> dict:
    """``{"commit", "dirty"}`` of the checkout this code runs from. The artifacts
    themselves do not count: they are the measurements' outputs, not code, and the
    commands of ``docs/artifacts/regenerate.sh`` run one after another in one checkout."""
    commit = _git("rev-parse", "HEAD") or "unknown"
    status = _git("status", "--porcelain", "--untracked-files=no", "--", ".",
                  ":(exclude)docs/artifacts")
    return {"commit": commit, "dirty": bool(status) if status is not None else None}


def begin() -> None:
    """Record the commit the measurement starts from (the CLI calls this before running a
    command given ``--artifact``): a long run's artifact names the code it ran, not the
    commit that happened to be checked out when it ended."""
    _AT_START.update(tree())


def stamp(argv: list[str] | None = None, started: float | None = None) -> dict:
    """Provenance of a measurement made by this process (command, commit, date, nproc).

    ``started``: the ``time.monotonic()`` at which the measurement began (default: this
    module's import, i.e. about when the command started). ``commit``/``dirty`` are the
    tree's at :func:`begin` if it was called, else now; ``commit_at_end`` says whether
    HEAD moved during the run.
    """
    end = tree()
    start = dict(_AT_START) or end
    return {
        "command": command_line(argv),
        "commit": start["commit"],
        "dirty": start["dirty"],
        "commit_at_end": end["commit"],
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "nproc": os.cpu_count(),
        "loadavg": [round(x, 2) for x in os.getloadavg()],
        "python": platform.python_version(),
        "daedalus": __version__,
        "seconds": round(time.monotonic() - (_T0 if started is None else started), 3),
    }


def write(path: str | Path, kind: str, raw, argv: list[str] | None = None,
          started: float | None = None) -> Path:
    """Write ``raw`` with its provenance to ``path`` (JSON, atomically); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"artifact": kind, "provenance": stamp(argv, started), "raw": raw}
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1, sort_keys=False, default=_plain) + "\n",
                   encoding="utf-8")
    os.replace(tmp, path)
    return path


def read(path: str | Path) -> dict:
    """Load an artifact; raises ArtifactError naming the file when it is not one."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ArtifactError(f"{path}: no such artifact") from None
    except (OSError, ValueError) as exc:
        raise ArtifactError(f"{path}: not readable as JSON ({exc})") from None
    if not isinstance(doc, dict) or not {"artifact", "provenance", "raw"} <= doc.keys():
        raise ArtifactError(f"{path}: not an artifact (needs artifact, provenance, raw)")
    return doc


def _plain(obj):
    """JSON for numpy scalars and arrays (the benchmarks return them)."""
    if hasattr(obj, "tolist"):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")
