"""``--artifact PATH``: the measuring commands write what they measured, with provenance.

Every measuring subcommand (experiment, evolve, bench) takes the option; the file is a
:mod:`daedalus.artifacts` document, and the docs cite it (docs/artifacts/README.md).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from daedalus.cli.errors import UserError

_STARTED = time.monotonic()


def add_artifact_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--artifact", type=Path, metavar="PATH",
                   help="also write the measured values with their provenance (command, "
                        "commit, date, nproc) to this JSON file, e.g. docs/artifacts/NAME.json")


def check_writable(path: Path) -> None:
    """Fail before a long measurement, not after it, when ``path`` cannot be written."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        probe = path.with_suffix(path.suffix + ".tmp")
        probe.touch()
        probe.unlink()
    except OSError as exc:
        raise UserError(f"--artifact {path}: cannot write ({exc.strerror or exc})") from None
    if path.is_dir():
        raise UserError(f"--artifact {path}: is a directory (give a file, e.g. NAME.json)")


def write_artifact(args, kind: str, raw) -> Path | None:
    """Write ``raw`` to ``args.artifact`` if given; returns the path written (or None)."""
    from daedalus import artifacts

    path = getattr(args, "artifact", None)
    if path is None:
        return None
    try:
        # a sweep's values each give their own seconds (daedalus.cli.experiment_sweep)
        return artifacts.write(path, kind, raw, started=getattr(args, "started", _STARTED))
    except OSError as exc:
        raise UserError(f"--artifact {path}: cannot write ({exc.strerror or exc})") from None
