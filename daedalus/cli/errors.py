"""The one error every subcommand raises for a user's mistake."""

from __future__ import annotations


class UserError(Exception):
    """An error caused by the user's input; printed as one line, exit code 2."""
