"""Learners by name: the built-in DAEDALUS learner and learners of your own.

A :class:`Learner` is a name, ``init`` and ``learn`` with the array contracts of
``agents.learner`` (below), and optionally the two functions that turn its settings
into a map and back (the settings cross to agent processes as that map).

How a mind names its learner (``MindConfig.learner``): one shape, a *learner choice*
with a ``name`` (what :func:`get_learner` resolves) and its ``settings``, or None for
fixed rules. :func:`learner_config` builds it: for ``daedalus`` the
``agents.learner.LearnerConfig`` itself (its name is "daedalus", its settings itself),
for any other learner a :class:`LearnerChoice` ``(name, settings)``. Everything below
dispatches by the name.

``get_learner(name)`` resolves, in order: the built-in ``daedalus``, a registered name,
an importable ``package.module:attr`` (a Learner, registered on first use), an entry
point of the group ``daedalus.learners`` (its object is a Learner of that name).

What crosses to an agent process is the NAME the mind was given and the settings map
(``agents.mind_config``): an agent resolves it again, so a user learner reaches agents
by ``module:attr`` (allowed by the agent's owner in ``$DAEDALUS_LEARNERS``) or an entry
point, like a force law (docs/security.md).

The contracts (N robots: 1 in an agent process, B x N stacked in ``world.online``):

- ``init(state, cfg) -> state``: ``state`` is an ``agents.mind.MindState``; put the
  learner's own per-robot arrays in ``state.learner`` (a dict of arrays with leading
  axis N, so ``MindState.select`` slices them). ``state.seed`` is an int (agent) or
  an ``(N,)`` int64 array (batch): draw randomness with ``agents.rng`` keyed by
  ``(state.seed, state.ids, tick)`` so both paths draw the same numbers.
- ``learn(state, perception, inbox, tick, cfg) -> (state, outbox)``: perception is an
  ``agents.perception.Perception`` (N robots); inbox the stacked ``agents.radio``
  inbox ``{kind: {"recv" (M,), "from" (M,), field: (M,) or "g" (M, G)}}`` (the
  dispatch converts an agent's message list to it); tick the int tick. Change
  ``state.rules (N, G)`` (within the law's bounds), ``state.worthiness (N,)``,
  ``state.mutation_rate (N,)`` as you decide, and add 1 to ``state.rules_version (N,)``
  of every robot whose rules changed. outbox: None (nothing sent) or
  ``{kind: rows}``, kinds of ``agents.radio.FIELDS`` built with
  ``agents.radio.outbox_rows`` (``send`` (M,) index in the state, ``to`` (M,) robot id
  or -1 broadcast, the kind's fields); the dispatch fills missing kinds with no rows,
  so ``radio.route_stacked`` and ``radio.outbox_to_messages`` take it unchanged.
  ``cfg`` is the ``agents.mind.MindConfig``; your settings are ``cfg.learner.settings``.
  Everything must be deterministic in (state, perception, inbox, tick, cfg):
  ``world.learner_conformance.check_learner`` holds it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from agents import radio
from agents.law_registry import spec_for
from agents.learner import LearnerConfig
from agents.learner import init_learner as _daedalus_init
from agents.learner import learn as _daedalus_learn
from agents.plugins import entry_point, import_path

BUILTIN = "daedalus"
ENTRY_POINTS = "daedalus.learners"
ALLOW_ENV = "DAEDALUS_LEARNERS"


class LearnerError(ValueError):
    """An unknown, unimportable or malformed learner: one line for the user."""


@dataclass(frozen=True)
class Learner:
    """One learner.

    name: a Python identifier; init: ``fn(state, cfg) -> state``; learn:
    ``fn(state, perception, inbox, tick, cfg) -> (state, outbox)`` (contracts in the
    module doc); config_from_dict: ``fn(map) -> settings`` (None: the settings are the
    map itself, ``{}`` by default); config_to_dict: ``fn(settings) -> map`` of plain values
    (msgpack-able; None: the settings already are such a map).
    """

    name: str
    init: Callable
    learn: Callable
    config_from_dict: Callable | None = None
    config_to_dict: Callable | None = None

    def settings_of(self, d: dict | None):
        """The settings object of a map (the wire form)."""
        if self.config_from_dict is None:
            return {} if d is None else dict(d)
        return self.config_from_dict({} if d is None else d)

    def settings_map(self, settings) -> dict:
        """The wire form (a map of plain values) of the settings."""
        if self.config_to_dict is None:
            return {} if settings is None else dict(settings)
        return self.config_to_dict(settings)


@dataclass(frozen=True)
class LearnerChoice:
    """``MindConfig.learner`` for a learner other than the built-in one (whose
    ``LearnerConfig`` is its own choice: the same two attributes).

    name: what :func:`get_learner` resolves, and what agent processes resolve again (a
    registered name, ``package.module:attr`` or an entry-point name); settings: the
    learner's settings object (``config_from_dict`` of a map), read by its ``learn`` as
    ``cfg.learner.settings``.
    """

    name: str
    settings: object = None

    def to_dict(self) -> dict:
        """The settings as a map (what crosses the wire under ``learner``)."""
        return get_learner(self.name).settings_map(self.settings)


DAEDALUS = Learner(BUILTIN, init=_daedalus_init, learn=_daedalus_learn,
                   config_from_dict=LearnerConfig.from_dict,
                   config_to_dict=LearnerConfig.to_dict)

LEARNERS: dict[str, Learner] = {}  # user learners by name
_IMPORTED: dict[str, Learner] = {}  # "module:attr" -> learner, once imported


def register_learner(learner: Learner) -> Learner:
    """Register a user learner under its name (again: replaces it); returns it."""
    if not isinstance(learner, Learner):
        raise LearnerError(f"a learner is a Learner, got {type(learner).__name__}")
    name = learner.name
    if not isinstance(name, str) or not name.isidentifier():
        raise LearnerError(f"learner name {name!r}: use a Python identifier")
    if name in (BUILTIN, "none"):
        raise LearnerError(f"learner name {name!r} is built in; choose another")
    for part in ("init", "learn"):
        if not callable(getattr(learner, part)):
            raise LearnerError(f"learner {name!r}: {part} is not callable")
    for part in ("config_from_dict", "config_to_dict"):
        fn = getattr(learner, part)
        if fn is not None and not callable(fn):
            raise LearnerError(f"learner {name!r}: {part} is not callable")
    LEARNERS[name] = learner
    return learner


def get_learner(name: str) -> Learner:
    """The learner called ``name``; :class:`LearnerError` (one line) if none."""
    if not isinstance(name, str):
        raise LearnerError(f"a learner is given by name, got {name!r}")
    if name == BUILTIN:
        return DAEDALUS
    if name in LEARNERS:
        return LEARNERS[name]
    if name in _IMPORTED:
        return _IMPORTED[name]
    if ":" in name:
        obj = import_path(name, "learner", LearnerError)
        if not isinstance(obj, Learner):
            raise LearnerError(f"learner {name!r} is a {type(obj).__name__}, not a Learner")
        _IMPORTED[name] = register_learner(obj)
        return obj
    obj = entry_point(ENTRY_POINTS, name)
    if obj is not None:
        if not isinstance(obj, Learner) or obj.name != name:
            raise LearnerError(f"entry point {name!r} ({ENTRY_POINTS}) is not "
                               f"Learner {name!r}")
        return register_learner(obj)
    known = ", ".join([BUILTIN] + sorted(LEARNERS))
    raise LearnerError(f"unknown learner {name!r}; known: {known} "
                       "(or give package.module:attr)")


def is_known(name: str) -> bool:
    """Whether this process knows a learner by this name or import path already
    (nothing would be imported to resolve it)."""
    return name == BUILTIN or name in LEARNERS or name in _IMPORTED


def learner_config(name: str, settings=None):
    """What ``MindConfig.learner`` holds for learner ``name`` with ``settings`` (its
    settings object, or a map of them): a ``LearnerConfig`` for ``daedalus`` (so its
    path is today's), else a :class:`LearnerChoice`."""
    learner = get_learner(name)
    if settings is None or isinstance(settings, dict):
        try:
            settings = learner.settings_of(settings)
        except (TypeError, ValueError) as exc:
            raise LearnerError(f"learner {name!r}: bad settings ({exc})") from None
    if learner is DAEDALUS:
        if not isinstance(settings, LearnerConfig):
            raise LearnerError(f"learner 'daedalus': settings must be a LearnerConfig or "
                               f"a map, got {type(settings).__name__}")
        return settings
    return LearnerChoice(name, settings)


def name_of(lc) -> str:
    """The name a ``MindConfig.learner`` (not None) is resolved by."""
    name = getattr(lc, "name", None)
    if not isinstance(name, str) or not hasattr(lc, "settings"):
        raise LearnerError(f"MindConfig.learner must be a learner choice (a name and its "
                           f"settings: learner_config(name, settings)), got "
                           f"{type(lc).__name__}")
    return name


def learner_of(lc) -> Learner:
    """The :class:`Learner` of a ``MindConfig.learner`` (not None)."""
    return get_learner(name_of(lc))


# ------------------------------------------------------------------ the dispatch
def init_learner(state, cfg):
    """``init`` of the learner ``cfg.learner`` names."""
    return learner_of(cfg.learner).init(state, cfg)


def learn(state, perception, inbox, tick: int, cfg):
    """``learn`` of the learner ``cfg.learner`` names; ``(state, outbox)``.

    DAEDALUS runs ``agents.learner.learn`` as it is. Another learner gets the stacked
    inbox (an agent's message list is converted) and its outbox is completed to every
    kind of ``agents.radio.FIELDS`` (None: no rows)."""
    if name_of(cfg.learner) == BUILTIN:
        return _daedalus_learn(state, perception, inbox, tick, cfg)
    genes = spec_for(cfg.law).size
    if inbox is None or isinstance(inbox, list):
        inbox = radio.inbox_from_messages(inbox, genes)
    state, outbox = learner_of(cfg.learner).learn(state, perception, inbox, tick, cfg)
    full = radio.empty_outbox(genes)
    if outbox is not None:
        unknown = set(outbox) - set(full)
        if unknown:
            raise LearnerError(f"learner {name_of(cfg.learner)!r} sent unknown message "
                               f"kinds {sorted(unknown)}; kinds: {sorted(full)}")
        full.update(outbox)
    return state, full
