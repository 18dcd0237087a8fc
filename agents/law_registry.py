"""Force laws by name: the built-in two and laws of your own (the extension point).

A :class:`ForceLaw` is a name, the alleles of one interaction block, and a plain-numpy
pair magnitude. Its genome has today's layout (``agents.genome``): three blocks
(robot-robot, obstacle-robot, goal-robot, alleles suffixed ``_r``, ``_o``, ``_g``) then
the friction ``fr`` in [0, 1]. **The last allele of a block is that block's fmax**: the
obstacle safety zone and the ``constant`` goal model read it.

``get_law(name)`` resolves, in order: a built-in (``lj``, ``newtonian``), a registered
name, an importable ``package.module:attr`` (a ForceLaw, registered on first use), an
entry point of the group ``daedalus.laws`` (its object is a ForceLaw).

Ids: the built-ins are ``genome.NEWTONIAN = 0`` and ``genome.LENNARD_JONES = 1``; a user
law gets the next id from 2 up when it is first registered, and keeps it if registered
again under the same name. **The id is process-local**; what scenario files, parameter
files and run records hold is the NAME (``[controller] law``), and what crosses to an
agent process is :func:`law_key` (an agent process re-resolves it with ``get_law``, so a
user law reaches agents only by ``module:attr`` or an entry point, like a fitness).

A user law runs in the batch engine on its reference path (plain numpy), or, if it
gives ``kernel`` (a numba ``@njit`` scalar twin of its magnitude), in the compiled
batch kernel built for it by ``world.kernel.factory``; agent processes always run the
reference path.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from agents import laws
from agents.genome import LAW_NAMES, LENNARD_JONES, NEWTONIAN, SPECS, GenomeSpec, block_spec
from agents.law_table import FIRST_USER_ID, USER_LAWS, LawError, user_law
from agents.plugins import entry_point, import_path

ENTRY_POINTS = "daedalus.laws"
__all__ = ["FIRST_USER_ID", "ForceLaw", "LawError", "get_law", "law_by_id", "law_id",
           "law_key", "law_name", "register_law", "spec_for"]


@dataclass(frozen=True)
class ForceLaw:
    """One force law.

    name: a Python identifier; alleles: one block's ``(name, low, high)`` triples, the
    last one the block's fmax; pair_magnitude: ``fn(genome (..., G), base, r (...),
    desired (...)) -> (...)``, the signed magnitude (positive = repulsive) of the block
    whose first allele is ``genome[..., base]``, clamped to ``±fmax`` of that block, r > 0
    and desired in world units, plain numpy (broadcasting over the leading axes);
    default_rules: the genome ``(G,)`` that ``rules = "default"`` means (None: a rules
    file must be given); kernel: None (the batch engine runs the reference path), or a
    numba ``@njit`` function ``(g (G,), base, r, desired) -> float``: the scalar twin of
    pair_magnitude, the same expressions in the same order so the compiled batch kernel
    equals the reference bit for bit (``world.law_conformance`` checks it).
    ``id`` and ``spec`` are filled in by :func:`register_law`.
    """

    name: str
    alleles: tuple
    pair_magnitude: Callable
    default_rules: np.ndarray | None = field(default=None, compare=False)
    kernel: object | None = None
    id: int = -1
    spec: GenomeSpec | None = field(default=None, compare=False)


def _builtin(law_id: int) -> ForceLaw:
    spec = SPECS[law_id]
    alleles = tuple((n[:-2], float(lo), float(hi)) for n, lo, hi in
                    zip(spec.names[:spec.block], spec.low, spec.high))
    name = {v: k for k, v in LAW_NAMES.items()}[law_id]
    return ForceLaw(name, alleles, lambda g, b, r, d: laws.pair_magnitude(law_id, g, b, r, d),
                    kernel="world.kernel", id=law_id, spec=spec)


LAWS: dict[str, ForceLaw] = {}  # user laws by name (by id: agents.law_table)
_KEYS: dict[int, str] = {}  # id -> the string another process resolves it by
_BUILTIN = {NEWTONIAN: None, LENNARD_JONES: None}


def register_law(law: ForceLaw) -> ForceLaw:
    """Register a user law; returns it with its ``id`` and ``spec`` filled in."""
    if not isinstance(law, ForceLaw):
        raise LawError(f"a force law is a ForceLaw, got {type(law).__name__}")
    name = law.name
    if not isinstance(name, str) or not name.isidentifier():
        raise LawError(f"law name {name!r}: use a Python identifier")
    if name in LAW_NAMES:
        raise LawError(f"law name {name!r} is built in; choose another")
    if not callable(law.pair_magnitude):
        raise LawError(f"law {name!r}: pair_magnitude is not callable")
    if law.kernel is not None:  # a numba dispatcher (checked without importing numba)
        if not (callable(law.kernel) and hasattr(law.kernel, "py_func")):
            raise LawError(f"law {name!r}: kernel must be a numba @njit function "
                           f"(g, base, r, desired) -> float, got {type(law.kernel).__name__}")
    try:
        alleles = tuple((str(a), float(lo), float(hi)) for a, lo, hi in law.alleles)
    except (TypeError, ValueError):
        raise LawError(f"law {name!r}: alleles must be (name, low, high) triples") from None
    if not alleles or any(not (lo <= hi) for _, lo, hi in alleles):
        raise LawError(f"law {name!r}: give at least one allele, each with low <= high")
    old = LAWS.get(name)
    law_id = old.id if old is not None else FIRST_USER_ID + len(LAWS)
    spec = block_spec(law_id, list(alleles))
    rules = law.default_rules
    if rules is not None:
        try:
            rules = spec.check(rules).copy()
        except ValueError as exc:
            raise LawError(f"law {name!r}: default_rules: {exc}") from None
    law = replace(law, alleles=alleles, default_rules=rules, id=law_id, spec=spec)
    LAWS[name] = USER_LAWS[law_id] = law
    _KEYS.setdefault(law_id, name)
    return law


def get_law(name: str | int) -> ForceLaw:
    """The law called ``name`` (or with that process-local id); :class:`LawError` if none."""
    if isinstance(name, (int, np.integer)) and not isinstance(name, bool):
        return law_by_id(int(name))
    if not isinstance(name, str):
        raise LawError(f"a law is given by name, got {name!r}")
    if name in LAW_NAMES:
        return law_by_id(LAW_NAMES[name])
    if name in LAWS:
        return LAWS[name]
    if ":" in name:
        obj = import_path(name, "law", LawError)
        if not isinstance(obj, ForceLaw):
            raise LawError(f"law {name!r} is a {type(obj).__name__}, not a ForceLaw")
        known = LAWS.get(obj.name)
        law = known if known is not None and known.pair_magnitude is obj.pair_magnitude \
            else register_law(obj)
        _KEYS[law.id] = name  # another process imports it the same way
        return law
    obj = entry_point(ENTRY_POINTS, name)
    if obj is not None:
        if not isinstance(obj, ForceLaw) or obj.name != name:
            raise LawError(f"entry point {name!r} ({ENTRY_POINTS}) is not ForceLaw {name!r}")
        return register_law(obj)
    known = ", ".join(sorted(LAW_NAMES) + sorted(LAWS))
    raise LawError(f"unknown law {name!r}; known: {known} (or give package.module:attr)")


def law_by_id(law_id: int) -> ForceLaw:
    """The law with a process-local id (0, 1 built in; 2 and up registered here)."""
    if law_id in _BUILTIN:
        if _BUILTIN[law_id] is None:
            _BUILTIN[law_id] = _builtin(law_id)
        return _BUILTIN[law_id]
    return user_law(law_id)


def law_key(law_id: int) -> str:
    """The string another process resolves this law by: its name, or the
    ``module:attr`` it was imported from."""
    if law_id in _BUILTIN:
        return law_by_id(law_id).name
    law_by_id(law_id)
    return _KEYS[law_id]


def is_known(name: str) -> bool:
    """Whether this process already knows a law by this name or import path (nothing
    would be imported to resolve it)."""
    return name in LAW_NAMES or name in LAWS or name in _KEYS.values()


def spec_for(law: int | str) -> GenomeSpec:
    """The genome spec for a law id or name (``"lj"``, ``"newtonian"``, a registered
    name, ``module:attr``, an id >= 2)."""
    if isinstance(law, str):
        return SPECS[LAW_NAMES[law]] if law in LAW_NAMES else get_law(law).spec
    return SPECS[law] if law in SPECS else law_by_id(law).spec


def law_name(law: int) -> str:
    """The name of a law id (a user law's: the string another process resolves)."""
    names = {v: k for k, v in LAW_NAMES.items()}
    return names[law] if law in names else law_key(law)


def law_id(name: str) -> int:
    """The (process-local) id of a law name: 0, 1 built in, >= 2 from the registry."""
    return LAW_NAMES[name] if name in LAW_NAMES else get_law(name).id
