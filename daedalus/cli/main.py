"""The ``daedalus`` command: one entry point, one module per subcommand.

Every subcommand module has ``add_parser(subparsers)`` and ``main(args) -> int``. User
mistakes (bad scenario, bad option, unreadable file) print one line and exit 2; no
traceback. Ctrl-C exits 130.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from daedalus import __version__
from daedalus.cli.errors import UserError

COMMANDS = {
    "run": "daedalus.cli.run",
    "batch": "daedalus.cli.batch",
    "world": "daedalus.cli.world",
    "agent": "daedalus.cli.agent",
    "launch": "daedalus.cli.launch",
    "evolve": "daedalus.cli.evolve",
    "experiment": "daedalus.cli.experiment",
    "observe": "daedalus.cli.observe",
    "replay": "daedalus.cli.replay",
    "report": "daedalus.cli.report",
    "command": "daedalus.cli.command",
    "emulate": "daedalus.cli.emulate",
    "bench": "daedalus.cli.bench",
    "scenarios": "daedalus.cli.scenarios",
    "tables": "daedalus.cli.tables",
    "readings": "daedalus.cli.readings",
    "shapes": "daedalus.cli.shapes",
    "credentials": "daedalus.cli.credentials",
}


class OneLineParser(argparse.ArgumentParser):
    """A mistake on the command line is one line and a pointer to --help, exit 2 (not
    the whole usage block before it)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see: {self.prog} --help)\n")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every subcommand, or of ``only`` that one (each module imported is
    start-up time: an agent process, started sixty times at once, imports only its own)."""
    parser = OneLineParser(
        prog="daedalus",
        description="Distributed evolution for swarm robotics (physicomimetics + DAEDALUS).",
    )
    parser.add_argument("--version", action="version", version=f"daedalus {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND",
                                parser_class=OneLineParser)
    sub.required = True
    for name, module in COMMANDS.items():
        if only is None or name == only:
            importlib.import_module(module).add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from agents.law_registry import LawError
    from agents.params import RulesError
    from world.scenario import ScenarioError

    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv[0] if argv and argv[0] in COMMANDS else None)
    args = parser.parse_args(argv)
    try:
        if getattr(args, "artifact", None):
            from daedalus import artifacts
            from daedalus.cli.artifact_opt import check_writable

            check_writable(args.artifact)
            artifacts.begin()
        return int(args.func(args) or 0)
    except (UserError, ScenarioError, RulesError, LawError) as exc:
        print(f"daedalus {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"daedalus {args.command}: interrupted", file=sys.stderr)
        return 130


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's last flush of a pipe whose reader
    is gone does not print a second error."""
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def run() -> None:
    try:
        try:
            code = main()
        finally:  # (a --help's SystemExit too)
            sys.stdout.flush()
    except BrokenPipeError:  # the reader went away (``| head``): stop quietly, as cat does
        _quiet_stdout()
        code = 141
    sys.exit(code)
