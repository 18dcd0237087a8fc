"""The cells of the generated tables: a number exactly as the artifact holds it, a yes/no,
and what a field the artifact does not carry reads as."""

from __future__ import annotations

NOT_RECORDED = "not recorded"


def num(x, fmt: str, unit: str = "") -> str:
    """``x`` as printed (never rescaled: the printed number is the artifact's value)."""
    if x is None or isinstance(x, bool) or not isinstance(x, (int, float)):
        return NOT_RECORDED
    return f"{x:{fmt}}{unit}"


def yes(x) -> str:
    return {True: "yes", False: "**no**"}.get(x, NOT_RECORDED)
