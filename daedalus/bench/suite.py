"""``daedalus bench tests``: how long the README's test command takes on a fresh clone.

Clones this checkout's HEAD into a temporary directory (a fresh machine's view: no
venv, no numba cache; the directory readable by every user, as a clone is), runs the
README's test line there verbatim (the same line as ``.ci/run``) and returns what it
measured: the whole command's seconds, pytest's own (from its last line), the kernel
warm-up's (tests/conftest.py prints it), the install's (the rest), the counts of
passed/failed/skipped tests, the exit code and the slowest tests (pytest's
``--durations``). Takes as long as the suite (about a quarter of an hour on a 2-core
machine).
"""

from __future__ import annotations

import os
import re
import subprocess
import tempfile
import time
from pathlib import Path

from daedalus.artifacts import ROOT

TIMEOUT = 5400.0  # s: CI's budget
WARM = re.compile(r"numba kernels ready for \d+ scenarios in [\d.]+ s[^(\n]*\((\d+) s with "
                  r"start-up\)")
LAST = re.compile(r"=+ (.*) in ([\d.]+)s")
SLOW = re.compile(r"^([\d.]+)s (call|setup|teardown) +(\S+)$", re.M)


def readme_test_line() -> str:
    """The test command of README.md (the line after "Run the tests:")."""
    text = (ROOT / "README.md").read_text()
    block = text.split("Run the tests:", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    return block.strip()


def counts(summary: str) -> dict:
    """``"560 passed, 2 skipped, 1 failed"`` -> ``{"passed": 560, ...}``."""
    return {k: int(n) for n, k in re.findall(r"(\d+) (\w+)", summary)}


def bench_tests(log_path: Path, report=print) -> dict:
    """Run the README's test line on a fresh clone of HEAD; what it measured. The test
    command's output goes to ``log_path``."""
    line = readme_test_line()
    with tempfile.TemporaryDirectory(prefix="daedalus-tests-") as tmp:
        os.chmod(tmp, 0o755)  # as a clone's directory: the tests act as other users too
        clone = Path(tmp) / "daedalus"
        report(f"cloning {ROOT} into {clone}; running: {line} (output: {log_path})")
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True, timeout=300)
        t0 = time.monotonic()
        with open(log_path, "w") as log:
            proc = subprocess.run(["bash", "-c", line], cwd=clone, stdout=log,
                                  stderr=subprocess.STDOUT, timeout=TIMEOUT)
        total = time.monotonic() - t0
    out = log_path.read_text(errors="replace")
    warm = WARM.search(out)
    last = LAST.findall(out)
    pytest_s = float(last[-1][1]) if last else None
    warm_s = float(warm.group(1)) if warm else None
    return {
        "command": line, "returncode": proc.returncode, "seconds": round(total, 1),
        "pytest_seconds": pytest_s, "warmup_seconds": warm_s,
        "install_seconds": (round(total - pytest_s - (warm_s or 0.0), 1)
                            if pytest_s is not None else None),
        "counts": counts(last[-1][0]) if last else {},
        # pytest's --durations (pyproject.toml): the slowest phases, seconds
        "slowest": [{"seconds": float(sec), "phase": phase, "test": test}
                    for sec, phase, test in SLOW.findall(out)],
    }


