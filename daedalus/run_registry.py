"""The runs of this OS user that are live on this machine, so that ``daedalus observe``
and ``daedalus command`` attach to your own run with no flag: its endpoint, run name
and credentials.

Each world started by ``daedalus run`` or ``daedalus world`` writes one entry,
``$XDG_STATE_HOME/daedalus/runs/<pid>.json`` (default ``~/.local/state``; directory
0700, file 0600), and removes it when it ends. An entry whose process is gone (a world
killed with ``kill -9``) is ignored and cleaned up by the next reader. An entry holds
no secret: the credentials stay in the run directory it names.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

from daedalus.security.files import private_dir, write_private


def registry_dir() -> Path:
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "daedalus" / "runs"


@dataclass
class LiveRun:
    run: str
    run_dir: Path
    endpoint: str
    pid: int
    started: float
    security: str


def register(run: str, run_dir: Path, endpoint: str, security: str) -> Path | None:
    """Record this process's world; returns the entry (None if it cannot be written:
    attaching then needs --run-dir, nothing else breaks)."""
    try:
        d = private_dir(registry_dir())
        path = d / f"{os.getpid()}.json"
        write_private(path, json.dumps({
            "run": run, "run_dir": str(Path(run_dir).resolve()), "endpoint": endpoint,
            "pid": os.getpid(), "boot_ticks": _start_ticks(os.getpid()),
            "started": time.time(), "security": security}))
        return path
    except OSError:
        return None


def unregister(path: Path | None) -> None:
    if path is not None:
        path.unlink(missing_ok=True)


def _start_ticks(pid: int) -> int | None:
    """When ``pid`` started (clock ticks since boot, /proc/PID/stat field 22)."""
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19])
    except (OSError, IndexError, ValueError):
        return None


def _alive(pid: int, started: int | None) -> bool:
    """``pid`` runs, and is the process that registered (not a reused pid)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return started is None or _start_ticks(pid) in (None, started)


def live() -> list[LiveRun]:
    """This user's live runs, newest first (stale entries removed)."""
    out = []
    try:
        entries = list(registry_dir().glob("*.json"))
    except OSError:
        return []
    for path in entries:
        try:
            d = json.loads(path.read_text())
            r = LiveRun(str(d["run"]), Path(d["run_dir"]), str(d["endpoint"]), int(d["pid"]),
                        float(d["started"]), str(d.get("security", "")))
        except (OSError, ValueError, KeyError, TypeError):
            continue
        if _alive(r.pid, d.get("boot_ticks")):
            out.append(r)
        else:
            path.unlink(missing_ok=True)
    return sorted(out, key=lambda r: r.started, reverse=True)
