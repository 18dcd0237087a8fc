"""``daedalus readings``: the thesis' headlines under each reading of its text.

Reads the artifacts of every reading (nothing is run), prints the tables as Markdown,
writes their values with ``--artifact`` and, with ``--docs FILE``, replaces the block
between ``<!-- readings:begin -->`` and ``<!-- readings:end -->`` in that file.
"""

from __future__ import annotations

import re
from pathlib import Path

from daedalus.cli.artifact_opt import add_artifact_option, write_artifact
from daedalus.cli.errors import UserError
from observer.experiments.sweeps import PATIENCES, SIGMAS, SWEEPS, artifact_name

A = Path("docs/artifacts")
P = A / "previous-defaults"
E = A / "restart-events"  # before a rules event had to change the rules
# reading -> (Chapter 5 artifact, Chapters 6-7 artifact)
COLUMNS = {
    "first build (particle goal, range mutation, no left-behind penalty)":
        (A / "first-build/experiment-offline.json", A / "first-build/experiment-online.json"),
    # the learner's changes do nothing offline (Chapter 5 runs no learner): its Chapter 5
    # cells are the defaults' grid
    "previous defaults (beacon 'not stuck', in the goal at the close, Ch. 7 from lj-evolved)":
        (A / "experiment-offline.json", P / "experiment-online.json"),
    "earlier rules events (an empty draw or reply restarted the patience; controls "
    "evolved on the field)":
        (A / "experiment-offline.json", E / "experiment-online.json"),
    "defaults (a rules event changes the rules; controls evolved on the corridor)":
        (A / "experiment-offline.json", A / "experiment-online.json"),
}
# Fig 7.2 setting -> its artifact (each an --only-paired run, or the full set)
FIG72 = {
    "defaults (the full set)": A / "experiment-online.json",
    "defaults, 30 runs (every curve)": A / "fig72-30.json",
    "defaults, 400 runs": A / "defaults-400.json",
    **{f"defaults, patience {k}": A / artifact_name("patience", k) for k in PATIENCES},
    **{f"defaults, sigma {k:g}": A / artifact_name("allele_sigma", k) for k in SIGMAS},
    "defaults, rules events as before (empty_events=restart)": A / "reading-empty-restart.json",
    "defaults, a mutated allele reflected at its bound": A / "reading-reflect.json",
    "defaults, no left-behind penalty": A / "reading-no-left-behind.json",
    "beyond the text: mutation range (rate as step size)": A / "reading-mutation-range.json",
    "beyond the text: received rules mutated": A / "reading-mutate-received.json",
    "earlier rules events (the full set)": E / "experiment-online.json",
    "earlier rules events, 400 runs": E / "defaults-400.json",
    "earlier rules events, no left-behind penalty": E / "reading-no-left-behind.json",
    "earlier rules events, first build's settings": E / "reading-first-build.json",
    "earlier rules events, mutation range": E / "reading-mutation-range.json",
    "earlier rules events, received rules mutated": E / "reading-mutate-received.json",
    "previous defaults (the full set)": P / "experiment-online.json",
    "previous defaults, 400 runs": P / "defaults-400.json",
}
BLOCK = re.compile(r"(<!-- readings:begin -->\n).*?(<!-- readings:end -->)", re.S)


def add_parser(sub) -> None:
    p = sub.add_parser("readings", help="the thesis' headlines under each reading, from "
                                        "docs/artifacts/")
    p.add_argument("--docs", default=None, metavar="FILE",
                   help="replace the readings block of this Markdown file (docs/results.md)")
    add_artifact_option(p)
    p.set_defaults(func=main)


def _raw(path: Path):
    from daedalus import artifacts

    if not path.exists():
        return None
    try:
        return artifacts.read(path)["raw"]
    except artifacts.ArtifactError as exc:
        raise UserError(str(exc)) from None


def main(args) -> int:
    from agents.learner import LearnerConfig
    from observer.experiments import readings as rd

    columns = {name: (_raw(off), _raw(on)) for name, (off, on) in COLUMNS.items()}
    fig72 = {name: raw for name, path in FIG72.items() if (raw := _raw(path)) is not None}
    doc = rd.readings(columns, fig72)
    doc["sweeps"] = {}
    defaults = LearnerConfig()
    for name, (field, values, integer) in SWEEPS.items():
        pts = []
        for v in values:
            raw = _raw(A / artifact_name(field, v))
            pts.append((v, None if raw is None else rd.difference(
                raw, "7.2", "DAEDALUS small/large 5%", "7.2", "NO DAEDALUS small/large")))
        if any(g is not None for _, g in pts):
            doc["sweeps"][name] = rd.sweep_choice(pts, getattr(defaults, field), integer)
    doc["sources"] = {"columns": {k: [str(p) for p in v] for k, v in COLUMNS.items()},
                      "fig_7_2": {k: str(v) for k, v in FIG72.items() if k in fig72}}
    text = rd.markdown(doc)
    if args.docs:
        path = Path(args.docs)
        try:
            old = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise UserError(f"{path}: {exc.strerror or exc}") from None
        if not BLOCK.search(old):
            raise UserError(f"{path}: no <!-- readings:begin --> ... <!-- readings:end --> block")
        path.write_text(BLOCK.sub(lambda m: m.group(1) + text + m.group(2), old),
                        encoding="utf-8")
    write_artifact(args, "readings", doc)
    print(text)
    return 0
