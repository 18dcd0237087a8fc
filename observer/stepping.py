"""The one loop that steps a batch of environments to their end, with reporters.

Every study measures a run by what it sees at each step: the metrics, the penalty terms
of the fitness, the robots lost, the rooms entered, the trap's exit. Each of those is a
:class:`Reporter` on this one loop (as Mesa's ``DataCollector`` reporters are on its
model's steps), so a study declares what one run measures and never writes the loop.
The reporters hear each step in the order given; what they read and compute is what the
loops written into each study did, in the same order, so their numbers are unchanged.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


class Reporter:
    """Hears every step of one batch: :meth:`before` with ``live (B,)`` (the
    environments not done yet) before the step, :meth:`after` with the step's
    ``StepResult`` and the same ``live``. Both do nothing unless overridden."""

    def before(self, live: np.ndarray) -> None:
        """Before a step; ``live (B,)`` bool: the environments that take it."""

    def after(self, res, live: np.ndarray) -> None:
        """After the step; ``res``: its ``StepResult``."""


def run_to_end(engine, *reporters: Reporter,
               progress: Callable[[int], None] | None = None):
    """Step ``engine`` (a ``BatchEngine`` or an ``OnlineEngine``) until every environment
    is done, each reporter hearing each step; ``progress(1)`` after each. The engine."""
    while not engine.done.all():
        live = ~engine.done
        for r in reporters:
            r.before(live)
        res = engine.step()
        for r in reporters:
            r.after(res, live)
        if progress is not None:
            progress(1)
    return engine


class Metrics(Reporter):
    """Feeds an ``observer.metrics.Accumulator`` (the performance module) each step."""

    def __init__(self, acc) -> None:
        self.acc = acc

    def after(self, res, live: np.ndarray) -> None:
        self.acc.update(res.tick, res.lcc, res.at_goal, res.inside, live, res.closed)
