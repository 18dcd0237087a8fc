"""Shipped and user parameter sets (force-law genomes) as JSON files.

A file holds ``{"law": "lj" | "newtonian", "params": {allele: value}, "provenance": {...}}``.
``default`` resolves to the evolved set of the law when one is shipped
(``<law>-evolved.json``), else to the hand-set one (``<law>-handset.json``); for a law
of your own (``agents.law_registry``) to its ``default_rules``.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np

from agents.genome import LAW_NAMES
from agents.law_registry import get_law, spec_for


class RulesError(ValueError):
    """A parameter file that cannot be used; the message names the file."""


def _shipped(name: str) -> Path | None:
    p = resources.files("agents") / "params" / f"{name}.json"
    return Path(str(p)) if p.is_file() else None


def resolve(law: str, name: str = "default") -> Path:
    """The file a rules name refers to for ``law``."""
    if name == "default":
        for cand in (f"{law}-evolved", f"{law}-handset"):
            p = _shipped(cand)
            if p is not None:
                return p
        raise RulesError(f"no shipped parameter set for law {law!r}")
    shipped = _shipped(name)
    if shipped is not None:
        return shipped
    path = Path(name)
    if not path.is_file():
        raise RulesError(f"{name}: no such parameter file (or shipped set)")
    return path


def read(path: Path) -> dict:
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise RulesError(f"{path}: cannot read parameter file ({exc})") from None
    if not isinstance(doc, dict) or "law" not in doc or "params" not in doc:
        raise RulesError(f"{path}: a parameter file needs 'law' and 'params'")
    return doc


def load(law: str, name: str = "default") -> np.ndarray:
    """The genome ``(G,)`` for ``law`` named ``name`` (``default``, a shipped name or a path)."""
    if name == "default" and law not in LAW_NAMES:
        user = get_law(law)
        if user.default_rules is None:
            raise RulesError(f"law {law!r} has no default_rules; give a parameter file")
        return user.default_rules.copy()
    path = resolve(law, name)
    doc = read(path)
    if doc["law"] != law:
        raise RulesError(f"{path}: holds a {doc['law']} law, not {law}")
    try:
        return spec_for(law).from_dict(doc["params"])
    except ValueError as exc:
        raise RulesError(f"{path}: {exc}") from None


def write(path: Path, law: str, genome: np.ndarray, provenance: dict) -> None:
    """Write a parameter file atomically."""
    doc = {"law": law, "params": spec_for(law).to_dict(genome), "provenance": provenance}
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    tmp.replace(path)
