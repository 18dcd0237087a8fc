"""How long the README's test command takes on a fresh clone, as an artifact.

Clones this checkout's HEAD into a temporary directory (a fresh machine's view: no
venv, no numba cache), runs the README's test line there verbatim (the same line as
``.ci/run``), and writes what it measured::

    .venv/bin/python benchmarks/time_tests.py --artifact docs/artifacts/test-suite.json

``raw``: the whole command's seconds, pytest's own (from its last line), the kernel
warm-up's (tests/conftest.py prints it), the install's (the rest), the counts of
passed/failed/skipped tests and the exit code. Takes as long as the suite (about a
quarter of an hour on a 2-core machine).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from daedalus import artifacts  # noqa: E402

TIMEOUT = 5400.0  # s: CI's budget
WARM = re.compile(r"numba kernels ready for \d+ scenarios in [\d.]+ s \((\d+) s with start-up\)")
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


def measure(log_path: Path) -> dict:
    line = readme_test_line()
    with tempfile.TemporaryDirectory(prefix="daedalus-tests-") as tmp:
        clone = Path(tmp) / "daedalus"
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


def main() -> int:
    p = argparse.ArgumentParser(prog="time_tests.py", description=__doc__.split("\n")[0])
    p.add_argument("--artifact", type=Path, default=Path("docs/artifacts/test-suite.json"),
                   help="where to write it (relative: to the repository)")
    p.add_argument("--log", type=Path, default=Path(tempfile.gettempdir()) / "time_tests.log",
                   help="the test command's output")
    args = p.parse_args()
    artifacts.begin()
    raw = measure(args.log)
    dest = args.artifact if args.artifact.is_absolute() else ROOT / args.artifact
    path = artifacts.write(dest, "test-suite", raw,
                           argv=[".venv/bin/python", "benchmarks/time_tests.py",
                                 "--artifact", str(args.artifact)])
    print(f"{raw['seconds']:.0f} s in all ({raw['counts']}); artifact: {path}")
    return 0 if raw["returncode"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
