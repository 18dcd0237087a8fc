"""Where fitness evaluations run: this process, a local process pool, or a Dask cluster.

An evaluator maps a list of picklable tasks (see ``observer.fitness.evaluate_task``)
to their results, in order. The pool uses the ``spawn`` start method (numba's threads
and fork do not mix) and pins numba to one thread per worker, so the workers share the
cores instead of oversubscribing them. Dask is the ``cluster`` extra; we never schedule
work ourselves beyond splitting it into tasks.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed


def _pin_numba() -> None:
    os.environ["NUMBA_NUM_THREADS"] = "1"


class SerialEvaluator:
    name = "serial"
    workers = 1

    def map(self, fn: Callable, tasks: Sequence) -> list:
        return [fn(t) for t in tasks]

    def imap(self, fn: Callable, tasks: Sequence) -> Iterator:
        """Results as they complete (here: in order)."""
        return (fn(t) for t in tasks)

    def close(self) -> None:
        pass


class PoolEvaluator:
    """A spawn process pool of ``workers`` processes (default: all local cores)."""

    name = "pool"

    def __init__(self, workers: int | None = None):
        self.workers = workers or os.cpu_count() or 1
        self._pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("spawn"),
                                         initializer=_pin_numba)

    def map(self, fn: Callable, tasks: Sequence) -> list:
        return list(self._pool.map(fn, tasks))

    def imap(self, fn: Callable, tasks: Sequence) -> Iterator:
        """Results as they complete, in any order."""
        futures = [self._pool.submit(fn, t) for t in tasks]
        for f in as_completed(futures):
            yield f.result()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskEvaluator:
    """Evaluate on a Dask cluster: ``address`` of its scheduler, or a ``Client``."""

    name = "dask"

    def __init__(self, address_or_client, timeout: float = 30.0):
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - depends on the extra being installed
            raise RuntimeError("--dask needs the cluster extra: "
                               "pip install 'daedalus-swarm[cluster]'") from None
        if isinstance(address_or_client, str):
            try:
                self._client = Client(address_or_client, timeout=timeout)
            except OSError as exc:
                raise RuntimeError(f"cannot reach the Dask scheduler {address_or_client}: {exc}"
                                   ) from None
            self._own = True
        else:
            self._client, self._own = address_or_client, False
        info = self._client.scheduler_info()
        self.workers = max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))

    def map(self, fn: Callable, tasks: Sequence) -> list:
        futures = self._client.map(fn, list(tasks), pure=False)
        return self._client.gather(futures)

    def imap(self, fn: Callable, tasks: Sequence) -> Iterator:
        from distributed import as_completed as dask_completed

        for f in dask_completed(self._client.map(fn, list(tasks), pure=False)):
            yield f.result()

    def close(self) -> None:
        if self._own:
            self._client.close()


def make_evaluator(workers: int | None = None, dask: str | None = None):
    """The evaluator asked for on the command line."""
    if dask:
        return DaskEvaluator(dask)
    if workers == 1:
        return SerialEvaluator()
    return PoolEvaluator(workers)
