"""Every number in the docs is found in the artifact it cites.

A doc declares where its numbers come from with an HTML comment::

    <!-- artifacts: docs/artifacts/bench-engine.json docs/artifacts/experiment-offline/ -->

The declaration holds until the next one or the next heading of level 1 or 2. Inside
it, every number of the prose and tables (not of code, commands, links or comments)
must equal a value of those files at the printed precision (57.9 matches 57.94 and
57.86; 76% matches 76.2 or 0.762). Files: JSON artifacts (every number, also inside
strings), CSV and Markdown written by a command, TOML scenarios, parameter files; a
directory means every such file in it. Three sources hold everywhere: the thesis'
numbers as the code states them (observer/thesis_*.py), the shipped scenarios and the
shipped parameter sets (configuration, not measurement).

Not numbers of a measurement, so skipped: table/figure/chapter/section/issue/line
references (``Table 5.13``, ``Figs 8.12-8.17``, ``§9.3``), dates and times, commit
hashes, version strings, ordinals (``1st``), and the digits of a word (``2-D``).
"""

from __future__ import annotations

import csv
import json
import math
import re
from dataclasses import dataclass, field
from decimal import ROUND_HALF_EVEN, ROUND_HALF_UP, Decimal, InvalidOperation
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DECL = re.compile(r"<!--\s*artifacts:\s*(.*?)-->", re.S)
NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?(?![\w])")
REFERENCE = re.compile(
    r"(?:(?:\b(?:Tables?|Figs?\.?|Figures?|Chapters?|Ch\.|Sections?|issues?|Eqs?\.?|eq|"
    r"lines?|Algorithm|Appendix|PRs?)|§)\s*)$", re.I)
WORDNUM = re.compile(r"(?:\d+-[A-Za-z])")


@dataclass
class Finding:
    doc: str
    line: int
    number: str
    context: str
    sources: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        src = ", ".join(self.sources) or "no artifact declared"
        return f"{self.doc}:{self.line}: {self.number!r} not in [{src}]: {self.context.strip()}"


def _numbers_of_text(text: str) -> set[float]:
    out = set()
    for m in NUMBER.finditer(text):
        try:
            out.add(float(m.group().replace(",", "")))
        except ValueError:
            pass
    return out


def _numbers_of_json(obj, out: set[float]) -> None:
    if isinstance(obj, bool):
        return
    if isinstance(obj, (int, float)):
        if math.isfinite(obj):
            out.add(float(obj))
    elif isinstance(obj, str):
        out |= _numbers_of_text(obj)
    elif isinstance(obj, dict):
        for k, v in obj.items():
            out |= _numbers_of_text(str(k))
            _numbers_of_json(v, out)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            _numbers_of_json(v, out)


def numbers_of_file(path: Path) -> set[float]:
    """Every number a source file holds (JSON, CSV, Markdown, TOML, text)."""
    out: set[float] = set()
    if path.is_dir():
        for p in sorted(path.rglob("*")):
            if p.suffix in (".json", ".csv", ".md", ".toml", ".txt"):
                out |= numbers_of_file(p)
        return out
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".json":
        _numbers_of_json(json.loads(text), out)
    elif path.suffix == ".csv":
        for row in csv.reader(text.splitlines()):
            for cell in row:
                out |= _numbers_of_text(cell)
    else:
        out |= _numbers_of_text(text)
    return out


def always_sources() -> dict[str, set[float]]:
    """The sources every doc may draw on: the thesis' numbers, scenarios, parameter sets."""
    from observer import thesis_offline, thesis_online
    from observer.experiments import maxelbot_report as mx

    thesis: set[float] = set()
    for mod in (thesis_offline, thesis_online):
        for name in dir(mod):
            if name.isupper():
                _numbers_of_json(_plain(getattr(mod, name)), thesis)
    _numbers_of_json(_plain(getattr(mx, "THESIS_SAYS", {})), thesis)
    config: set[float] = set()
    for p in sorted((ROOT / "world" / "scenarios").glob("*.toml")):
        config |= numbers_of_file(p)
    for p in sorted((ROOT / "agents" / "params").glob("*.json")):
        doc = json.loads(p.read_text(encoding="utf-8"))
        _numbers_of_json(doc.get("params"), config)
    return {"thesis (observer/thesis_*.py)": thesis, "scenarios and parameter sets": config}


def _plain(obj):
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (int, float, str)) or obj is None:
        return obj
    return str(obj)


def matches(printed: str, values: set[float]) -> bool:
    """``printed`` (as in the doc) equals some value at the printed precision."""
    text = printed.replace(",", "").lstrip("+")
    decimals = len(text.split(".")[1]) if "." in text else 0
    return Decimal(text) in _rounded(values, decimals)


_ROUNDED: dict[tuple[int, int, int], tuple[set[float], set[Decimal]]] = {}


def _rounded(values: set[float], decimals: int) -> set[Decimal]:
    """Every value of ``values`` (and 100 times it: a percentage of a fraction) rounded to
    ``decimals`` places every way a person or Python rounds it: from the shortest decimal
    of the float (as a person rounds it) and from its exact binary value (as Python's
    f"{v:.1f}" does: 29.15 prints 29.1), half up and half even. Kept per set and
    precision, since a doc asks the same sources for hundreds of numbers."""
    key = (id(values), len(values), decimals)
    hit = _ROUNDED.get(key)
    if hit is not None and hit[0] is values:
        return hit[1]
    quantum = Decimal(1).scaleb(-decimals)
    out: set[Decimal] = set()
    for v in values:
        for scaled in (v, v * 100.0):
            for d in (Decimal(repr(scaled)), Decimal(scaled)):
                for mode in (ROUND_HALF_UP, ROUND_HALF_EVEN):
                    try:
                        out.add(d.quantize(quantum, rounding=mode))
                    except InvalidOperation:  # too many digits at this precision
                        pass
    _ROUNDED[key] = (values, out)
    return out


def _strip(line: str) -> str:
    """The prose of a Markdown line: no inline code, links' targets, comments, images."""
    line = re.sub(r"`[^`]*`", " ", line)
    line = re.sub(r"!\[[^\]]*\]\([^)]*\)", " ", line)
    line = re.sub(r"\]\([^)]*\)", "] ", line)
    line = re.sub(r"<!--.*?-->", " ", line)
    line = re.sub(r"https?://\S+", " ", line)
    line = re.sub(r"\b\d{4}-\d{2}-\d{2}(?:[T ][\d:]+Z?)?", " ", line)  # dates
    line = re.sub(r"\b\d{1,2}:\d{2}(?::\d{2})?\b", " ", line)  # times
    line = re.sub(r"\b[0-9a-f]{7,40}\b", " ", line)  # commit hashes
    line = re.sub(r"\bv?\d+\.\d+\.\d+\b", " ", line)  # versions
    line = re.sub(r"\b[\w./-]+\.(?:py|md|json|csv|png|toml|txt|dmr)\b", " ", line)  # paths
    return line


def check_doc(path: Path, always: dict[str, set[float]] | None = None,
              cache: dict[str, set[float]] | None = None) -> list[Finding]:
    """Every number of ``path`` not found in its declared sources (empty: all found)."""
    always = always_sources() if always is None else always
    cache = {} if cache is None else cache
    rel = str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)
    findings: list[Finding] = []
    declared: list[str] = []
    pool: set[float] = set().union(*always.values())
    in_code = False
    lines = path.read_text(encoding="utf-8").splitlines()
    for i, raw in enumerate(lines):  # fenced code is commands or generated output
        fence = raw.lstrip().startswith("```")
        if fence or in_code:
            lines[i] = "" if not fence else "```"
        in_code = in_code != fence
    text = "\n".join(lines)
    for m in DECL.finditer(text):  # a multi-line declaration counts from its first line
        text = text.replace(m.group(), m.group().replace("\n", " "))
    # inline code may span a line break: blank it, keeping the line numbers
    text = re.sub(r"`[^`]*`", lambda m: re.sub(r"[^\n]", " ", m.group()), text)
    for no, raw in enumerate(text.splitlines(), 1):
        if raw == "```":
            continue
        decl = DECL.search(raw)
        if decl:
            declared = decl.group(1).split()
            pool = set().union(*always.values())
            for src in declared:
                if src not in cache:
                    p = ROOT / src
                    if not p.exists():
                        findings.append(Finding(rel, no, src, "declared artifact is missing"))
                        cache[src] = set()
                    else:
                        cache[src] = numbers_of_file(p)
                pool |= cache[src]
            continue
        if re.match(r"#{1,2} ", raw):
            declared, pool = [], set().union(*always.values())
        line = _strip(raw)
        for m in NUMBER.finditer(line):
            before = line[:m.start()]
            if REFERENCE.search(before) or WORDNUM.match(line, m.start()):
                continue
            if re.match(r"\s*(?:st|nd|rd|th)\b", line[m.end():]):
                continue
            if re.search(r"(?:Tables?|Figs?\.?|Figures?|Chapters?|§)\s*[\d.]+\s*[-/,]\s*$",
                         before):
                continue  # the second of "Figs 8.12-8.17" or "Tables 5.1/5.2"
            if re.search(r"(?:Tables?|Figs?\.?|Figures?)\s*[\d.\s,/-]*(?:and|or)\s*$", before):
                continue  # "Figs 5.4 and 5.5"
            if not matches(m.group(), pool):
                findings.append(Finding(rel, no, m.group(), raw, declared))
    return findings
