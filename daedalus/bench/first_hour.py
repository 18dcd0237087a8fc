"""``daedalus bench first-hour``: docs/first-hour.md's commands, run as printed, timed.

Reads every command of the page's ``sh`` blocks, fills in RUN (a fresh run directory)
and PORT (a free loopback port) and runs them in the page's order, the way a newcomer
would: the small run to its end; the world, then the launcher beside it; the observer
until it shows the by-hand run ticking; the Maxelbot emulator until it prints its hint;
``command stop``, which ends the world and the launcher; the experiment and the movie
to their ends. ``pip`` lines are not run (they need the registry). Returns, per
command, its wall seconds (to its end, or to the line it is waited for), its exit code
and what it printed (stdout and stderr, each cut to its first and last lines).
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from daedalus.artifacts import ROOT

PAGE = ROOT / "docs" / "first-hour.md"
KEEP = 12  # lines of each stream kept at each end
TIMEOUT = 300.0  # s: the longest any one command of the page may take here


class WalkError(RuntimeError):
    """A command of the page did not do what the page says within its time."""


def page_commands(page: Path = PAGE) -> list[str]:
    """Every command line of the page's ``sh`` blocks, in order."""
    blocks = re.findall(r"```sh\n(.*?)```", page.read_text(encoding="utf-8"), re.S)
    return [ln.strip() for b in blocks for ln in b.splitlines() if ln.strip()]


def daedalus_exe() -> list[str]:
    """The installed ``daedalus`` entry point beside this Python (else ``-m daedalus``)."""
    exe = shutil.which("daedalus", path=str(Path(sys.executable).parent))
    return [exe] if exe else [sys.executable, "-m", "daedalus"]


def argv(cmd: str, run_dir: Path, port: int) -> list[str]:
    """``cmd`` as an argument list with RUN and PORT filled in; refuses a placeholder
    left unfilled (an upper-case word of its own)."""
    toks = [str(run_dir) + t[3:] if t == "RUN" or t.startswith("RUN/") else t
            for t in shlex.split(cmd.replace("PORT", str(port)))]
    if toks[0] != "daedalus" or any(re.fullmatch(r"[A-Z]{2,}", t) for t in toks):
        raise WalkError(f"not a daedalus command with its placeholders filled: {cmd}")
    return daedalus_exe() + toks[1:]


def free_port() -> int:
    """A loopback TCP port nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex(("127.0.0.1", port)) == 0


def _cut(text: str) -> list[str]:
    lines = text.splitlines()
    return lines if len(lines) <= 2 * KEEP else [*lines[:KEEP], "...", *lines[-KEEP:]]


class _Walk:
    """The page's processes in one working directory; all stopped at the end."""

    def __init__(self, work: Path, report):
        self.work, self.report = work, report
        self.run_dir, self.port = work / "run", free_port()
        self.env = {**os.environ, "XDG_STATE_HOME": str(work / "state")}
        self.procs: list[tuple[subprocess.Popen, float, Path]] = []
        self.steps: list[dict] = []

    def start(self, cmd: str) -> tuple[subprocess.Popen, float, Path]:
        """``cmd`` in the background, its output (both streams) into a file."""
        out = self.work / f"out-{len(self.procs)}.txt"
        f = open(out, "w")  # noqa: SIM115 (closed with the process, in stop_all)
        p = subprocess.Popen(argv(cmd, self.run_dir, self.port), cwd=self.work, env=self.env,
                             stdin=subprocess.DEVNULL, stdout=f, stderr=subprocess.STDOUT,
                             text=True, start_new_session=True)
        f.close()
        entry = (p, time.monotonic(), out)
        self.procs.append(entry)
        return entry

    def run(self, cmd: str) -> dict:
        """``cmd`` to its end; its step."""
        self.report(f"  {cmd}")
        t0 = time.monotonic()
        try:
            done = subprocess.run(argv(cmd, self.run_dir, self.port), cwd=self.work,
                                  env=self.env, stdin=subprocess.DEVNULL, capture_output=True,
                                  text=True, timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            raise WalkError(f"{cmd}: still running after {TIMEOUT:.0f} s") from None
        return self._step(cmd, time.monotonic() - t0, done.returncode, done.stdout,
                          done.stderr, "to its end")

    def wait_for(self, entry, cmd: str, pattern: str | None, until: str) -> dict:
        """Wait until the background ``entry`` prints ``pattern`` (None: until PORT
        accepts connections); its step so far."""
        p, t0, out = entry
        deadline = t0 + TIMEOUT

        def seen() -> bool:
            if pattern is None:
                return _listening(self.port)
            return re.search(pattern, out.read_text(errors="replace")) is not None

        while not seen():
            if p.poll() is not None or time.monotonic() > deadline:
                raise WalkError(f"{cmd}: never printed {pattern!r}:\n"
                                + "\n".join(_cut(out.read_text(errors="replace"))))
            time.sleep(0.2)
        return self._step(cmd, time.monotonic() - t0, None, out.read_text(errors="replace"),
                          "", until)

    def finish(self, entry, cmd: str, until: str = "to its end") -> dict:
        """Wait for the background ``entry`` to end; its step."""
        p, t0, out = entry
        try:
            p.wait(timeout=max(1.0, t0 + TIMEOUT - time.monotonic()))
        except subprocess.TimeoutExpired:
            raise WalkError(f"{cmd}: still running after {TIMEOUT:.0f} s") from None
        return self._step(cmd, time.monotonic() - t0, p.returncode,
                          out.read_text(errors="replace"), "", until)

    def _step(self, cmd, seconds, code, stdout, stderr, until) -> dict:
        def shown(text: str) -> list[str]:  # the page's own words for the scratch paths
            return _cut(text.replace(str(self.run_dir), "RUN").replace(str(self.work), "."))

        step = {"command": cmd, "seconds": round(seconds, 1), "until": until,
                "returncode": code, "stdout": shown(stdout), "stderr": shown(stderr)}
        self.steps.append(step)
        self.report(f"    {step['seconds']} s ({until}), exit {code}")
        return step

    def stop_all(self) -> None:
        for p, _, _ in self.procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p, _, _ in self.procs:
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=10)


def walk(work: Path, report=print) -> dict:
    """Run the page's commands in ``work`` (a fresh directory); what each took and
    printed (RUN for the run directory): ``{"steps": [{command, seconds, until, returncode, stdout,
    stderr}], "pip": [lines not run]}``. Raises WalkError when one does not do what the
    page says."""
    cmds = page_commands()
    by = {c.split()[1]: c for c in cmds if c.startswith("daedalus ")}
    w = _Walk(Path(work), report)
    try:
        w.run(by["run"])
        world = w.start(by["world"])
        w.wait_for(world, by["world"], None, "to its router listening")
        launch = w.start(by["launch"])
        observe = w.start(by["observe"])
        w.wait_for(observe, by["observe"], r"tick \d{2,} running", "to the run ticking")
        emulate = w.start(by["emulate"])
        w.wait_for(emulate, by["emulate"], r"--credentials", "to its hint")
        w.run(by["command"])
        w.finish(world, by["world"], "to its end, after the stop")
        w.finish(launch, by["launch"], "to its end, after the stop")
        w.finish(observe, by["observe"], "to its end, after the stop")
        w.run(by["experiment"])
        w.run(by["report"])
    finally:
        w.stop_all()
    return {"steps": w.steps,
            "pip": [c for c in cmds if c.startswith("pip ")]}


def bench_first_hour(report=print) -> dict:
    """:func:`walk` in a temporary directory; the artifact's measured part."""
    with tempfile.TemporaryDirectory(prefix="daedalus-first-hour-") as tmp:
        t0 = time.monotonic()
        out = walk(Path(tmp), report)
        out["seconds"] = round(time.monotonic() - t0, 1)
    return out
