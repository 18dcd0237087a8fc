"""The outer part every ``daedalus experiment`` command shares, written once.

A study command parses its options, then runs inside one :class:`StudyRun`: the output
folder (``--out``, default ``runs/experiment-NAME-TIME``), the evaluator's lifetime
(``--workers``, ``--dask``; closed however the study ends), progress lines on stderr
with the time left, the wall time, the artifact (``--artifact``) and the final answer:
the result as JSON (``--json``) or a short text. The study itself (cells, runs,
reports) lives in ``observer.experiments``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from daedalus.cli.artifact_opt import write_artifact
from daedalus.cli.common import print_json
from daedalus.cli.errors import UserError


class StudyRun:
    """One study command's run: ``with StudyRun(args, "rooms") as run: ...``.

    ``pool``: open an evaluator (``run.evaluator``) from ``--workers`` / ``--dask``
    (``workers`` replaces ``args.workers`` when given; 1 opens a serial one);
    ``run.out`` is the output folder, made on entry."""

    def __init__(self, args, name: str, *, pool: bool = True, workers: int | None = None):
        self.args, self.name, self.pool = args, name, pool
        self._workers = workers
        self.evaluator = None
        out = getattr(args, "out", None)
        self.out = Path(out) if out else Path("runs") / (
            f"experiment-{name}-{time.strftime('%Y%m%d-%H%M%S')}")
        self.t0 = time.monotonic()

    def __enter__(self) -> StudyRun:
        from observer.evaluators import make_evaluator

        try:
            self.out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:  # a file there, or no right to write: one line, before any run
            raise UserError(f"--out {self.out}: cannot make the folder "
                            f"({exc.strerror or exc})") from None
        if self.pool:
            workers = self._workers or getattr(self.args, "workers", None)
            try:
                self.evaluator = make_evaluator(workers, getattr(self.args, "dask", None))
            except RuntimeError as exc:  # a Dask address that does not answer, say
                raise UserError(str(exc)) from None
        self.t0 = time.monotonic()
        return self

    def __exit__(self, *exc) -> None:
        if self.evaluator is not None:
            self.evaluator.close()

    @property
    def workers(self) -> int:
        return self.evaluator.workers if self.evaluator is not None else 1

    @property
    def wall(self) -> float:
        """Seconds since the study started."""
        return time.monotonic() - self.t0

    def say(self, line: str) -> None:
        """A progress line on stderr (stdout stays the answer's)."""
        print(line, file=sys.stderr, flush=True)

    def left(self, done: int, total: int) -> float:
        """Seconds still to go at ``done`` of ``total`` items, at the pace so far."""
        return self.wall / max(done, 1) * (total - done)

    def finish(self, result: dict, text, **artifact_extra) -> int:
        """Write the artifact (``result`` and ``artifact_extra``, with the workers), then
        print ``result`` as JSON under ``--json``, else ``text()`` (a line or several).
        The command's exit code."""
        write_artifact(self.args, f"experiment-{self.name}",
                       {**result, "workers": self.workers, **artifact_extra})
        collect = getattr(self.args, "collect", None)
        if collect is not None:  # one value of a sweep under --json: printed with the rest
            collect.append(result)
        elif getattr(self.args, "json", False):
            print_json(result)
        else:
            print(text(), flush=True)
        return 0
