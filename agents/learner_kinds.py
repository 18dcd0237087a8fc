"""The one road from a learner kind plus options to its ``LearnerConfig``.

A kind names one of the thesis' DAEDALUS learners: ``obstacle`` copies better
neighbours' obstacle-robot rules (Ch. 6.4), ``mutate`` lets a stuck robot mutate (Ch.
6.5), ``receive`` lets it receive a moving neighbour's robot-robot rules (Ch. 7);
``none`` keeps the rules fixed. The command line (``--learner``), the experiments'
curves and cells and the API all turn a kind into its configuration here, so a new
setting is a ``LearnerConfig`` field and nothing else: every option is passed through
by its field name, and an option wins over the kind's own value.
"""

from __future__ import annotations

from agents.learner import LearnerConfig

# kind -> the LearnerConfig fields the kind sets (an option given by name wins)
KINDS: dict[str, dict] = {
    "obstacle": {"copy_obstacle": True, "survival": "none", "panic_rate": 0.05},
    "mutate": {"copy_obstacle": False, "survival": "mutate", "panic_rate": 0.05},
    "receive": {"copy_obstacle": False, "survival": "receive", "panic_rate": None},
}
LEARNERS = ("none", *KINDS)  # what --learner accepts
SWITCHES = ("warn", "credit", "gas")  # beyond the thesis, each a bool field


def learner_of(kind: str, switches=(), **options) -> LearnerConfig | None:
    """The ``LearnerConfig`` of learner ``kind`` (None for ``"none"``: fixed rules) with
    ``switches`` (names of :data:`SWITCHES`) on and ``options`` (``LearnerConfig``
    fields by name, e.g. ``patience=40``, ``extended=True``) over the kind's values.
    ValueError, naming what is wrong, for an unknown kind, switch or option."""
    if kind == "none":
        return None
    if kind not in KINDS:
        raise ValueError(f"learner {kind!r}: one of {', '.join(LEARNERS)}")
    unknown = [s for s in switches if s not in SWITCHES]
    if unknown:
        raise ValueError(f"unknown switch {unknown[0]!r}: one of {', '.join(SWITCHES)}")
    fields = LearnerConfig.__dataclass_fields__
    bad = [name for name in options if name not in fields]
    if bad:
        raise ValueError(f"unknown learner option {bad[0]!r}")
    return LearnerConfig(**{**KINDS[kind], **{s: True for s in switches}, **options})
