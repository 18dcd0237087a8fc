"""``daedalus tables``: regenerate README.md's performance tables from the artifacts.

``--check`` changes nothing: it exits 1 naming every block that differs from what
docs/artifacts/ (and the evolved parameter sets' provenance) give.
"""

from __future__ import annotations

import sys
from pathlib import Path

from daedalus.cli.errors import UserError


def add_parser(sub) -> None:
    p = sub.add_parser("tables", help="regenerate README.md's performance tables from "
                                      "docs/artifacts/ (--check: only compare)")
    p.add_argument("--check", action="store_true",
                   help="exit 1 if README.md differs from what the artifacts give")
    p.add_argument("--readme", default=None, metavar="PATH", help="default: README.md")
    p.add_argument("--artifacts", default=None, metavar="DIR",
                   help="default: docs/artifacts")
    p.set_defaults(func=main)


def main(args) -> int:
    from daedalus import tables

    code = _one(args, Path(args.readme) if args.readme else tables.README,
                lambda: tables.generate(args.artifacts))
    if args.readme is None:  # the project's own docs: docs/distributed.md's blocks too
        code = max(code, _one(args, tables.DOCS, lambda: tables.generate_docs(args.artifacts)))
        code = max(code, _one(args, tables.RESULTS,
                              lambda: tables.generate_results(args.artifacts)))
        code = max(code, _one(args, tables.FIRST_HOUR,
                              lambda: tables.generate_first_hour(args.artifacts)))
    return code


def _one(args, readme: Path, make) -> int:
    from daedalus import tables

    try:
        text = readme.read_text(encoding="utf-8")
    except OSError as exc:
        raise UserError(f"{readme}: {exc.strerror or exc}") from None
    try:
        blocks = make()
        new = tables.render(text, blocks)
    except tables.TablesError as exc:
        raise UserError(f"{readme}: {exc}") from None
    if args.check:
        bad = tables.differing(text, blocks)
        for name in bad:
            print(f"{readme}: block '{name}' differs from what the artifacts give "
                  f"(run: daedalus tables)", file=sys.stderr)
        if not bad:
            print(f"{readme}: {len(blocks)} blocks match the artifacts")
        return 1 if bad else 0
    if new != text:
        readme.write_text(new, encoding="utf-8")
        print(f"{readme}: regenerated {', '.join(tables.differing(text, blocks))}")
    else:
        print(f"{readme}: already up to date")
    return 0
