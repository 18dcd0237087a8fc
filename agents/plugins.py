"""Finding a user's code by name, for the extension points (force laws, learners,
fitnesses): ``package.module:attr`` import paths and installed entry points.

The registries (``agents.law_registry``, ``agents.learner_registry``,
``observer.fitness``) decide what a name may be and check what they get; this module
only finds it, with one-line errors of the caller's kind.
"""

from __future__ import annotations

import importlib


def import_path(name: str, what: str, error: type[Exception]) -> object:
    """The object ``package.module:attr`` names; ``error`` (one line) if it cannot be
    imported. ``what`` is the kind of thing, for the message ("law", "learner", ...)."""
    mod, _, attr = name.partition(":")
    try:
        return getattr(importlib.import_module(mod), attr)
    except (ImportError, AttributeError, ValueError) as exc:
        raise error(f"{what} {name!r}: cannot import it ({exc})") from None


def entry_point(group: str, name: str) -> object | None:
    """The object installed as entry point ``name`` of ``group``, or None."""
    # lazy: importlib.metadata (about 20 ms) only for an entry-point name
    from importlib.metadata import entry_points

    for ep in entry_points(group=group):
        if ep.name == name:
            return ep.load()
    return None
