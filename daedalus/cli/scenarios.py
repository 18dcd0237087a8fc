"""``daedalus scenarios``: list the built-in scenarios and every knob with its range."""

from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser("scenarios", help="list built-in scenarios and the knobs of a scenario file")
    p.set_defaults(func=main)


def main(args) -> int:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    from world.scenario import KNOBS, builtin_names

    console = Console()
    console.print("built-in scenarios: " + ", ".join(builtin_names()))
    t = Table(title=escape("scenario knobs ([section] key)"))
    for col in ("section", "key", "type", "default", "allowed", "meaning"):
        t.add_column(col)
    for k in KNOBS:
        allowed = ", ".join(map(str, k.choices)) if k.choices else (
            f"{k.low:g} .. {k.high:g}" if k.low is not None else "")
        t.add_row(k.section, k.key, k.kind.__name__, escape(str(k.default)), allowed,
                  escape(k.help))
    console.print(t)
    return 0
