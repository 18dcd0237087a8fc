"""Option helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import json
import sys

from daedalus.cli.errors import UserError


class DefaultsHelp(argparse.ArgumentDefaultsHelpFormatter):
    """Defaults in the help, once: not for None, False or an option whose help already
    says its default."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default is None or action.default is False or "default" in text:
            return text
        return super()._get_help_string(action)


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


# a command-line option -> the scenario knob it sets, for every command that takes one
SCENARIO_KNOBS = {"law": "controller_law", "rules": "controller_rules",
                  "robots": "robots_count", "obstacles": "obstacles_count",
                  "steps": "world_steps", "safety_zone": "obstacles_safety_zone",
                  "occlusion": "obstacles_occlusion", "seed": "world_seed"}


def add_robots_option(p, default: str) -> None:
    """``--robots N``, the swarm's size, as every command declares it; ``default`` says
    what it is when not given."""
    p.add_argument("--robots", type=positive_int, help=f"robots (default: {default})")


def scenario_overrides(args, only=tuple(SCENARIO_KNOBS)) -> dict:
    """The scenario knobs that the options ``only`` of ``args`` set (those given)."""
    out = {}
    for opt in only:
        value = getattr(args, opt, None)
        if value is not None:
            out[SCENARIO_KNOBS[opt]] = value
    return out


def add_scenario_options(p: argparse.ArgumentParser, default: str = "field") -> None:
    p.add_argument("--scenario", default=default,
                   help=f"built-in scenario name or a .toml file (default: {default})")
    p.add_argument("--law", choices=["lj", "newtonian"], help="force law (default: the scenario's)")
    p.add_argument("--rules", help="parameter set: 'default', a shipped name or a JSON file")
    add_robots_option(p, "the scenario's")
    p.add_argument("--obstacles", type=non_negative_int, help="obstacles per stage")
    p.add_argument("--steps", type=positive_int, help="steps allowed per stage")
    p.add_argument("--safety-zone", action="store_true", default=None,
                   help="obstacles sensed from Ro + 25, fmax repulsion inside Ro + 10")
    p.add_argument("--occlusion", action=argparse.BooleanOptionalAction, default=None,
                   help="obstructed perception on/off (default: the scenario's)")


def scenario_from_args(args):
    from world import scenario

    return scenario.load(args.scenario, **scenario_overrides(args))


def rules_for(sc):
    from agents import params

    return params.load(sc.controller_law, sc.controller_rules)


def progress_bar(console=None, enabled: bool = True):
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console or Console(stderr=True),
        disable=not enabled,
        transient=False,
    )


def print_json(obj) -> None:
    json.dump(obj, sys.stdout, indent=2)
    sys.stdout.write("\n")


def open_client_session(args, role: str):
    """A Zenoh client session logged in as ``role`` (observer, operator) to the run the
    command attaches to (``security_opts.client_login``: ``--credentials``,
    ``--run-dir``, or this user's only live run; else ``args.connect``, default
    loopback); sets ``args.connect`` and ``args.run``. User mistakes and a refused
    login become ``UserError`` (one line, exit 2)."""
    import zenoh

    from agents.discovery import zenoh_error
    from agents.protocol.transport import check_endpoint, zenoh_config
    from daedalus.cli.security_opts import client_login

    connect, args.run, kwargs = client_login(args, role)
    connect = args.connect = connect or "tcp/127.0.0.1:7447"
    try:
        check_endpoint(connect)
        cfg = zenoh_config("client", connect=[connect], **kwargs)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    try:
        return zenoh.open(cfg)
    except Exception as exc:  # zenoh raises its own error type for unreachable routers
        why = ("" if "user" in kwargs else
               " (no credentials given: a secured run refuses a login without them; pass "
               "--run-dir RUN or --credentials DIR)")
        raise UserError(f"cannot open a session at {connect}: {zenoh_error(exc)}{why}"
                        ) from None


def security_words(security: str | None) -> str:
    """How a run is secured, in words a newcomer reads, its technical name in brackets."""
    from world.options import OPEN_WARNING

    return {"usrpwd+ACL": "each agent its own login (usrpwd + ACL)",
            "usrpwd+ACL+TLS": "each agent its own login, over TLS (usrpwd + ACL + TLS)",
            "open": f"WARNING: {OPEN_WARNING}"}.get(security or "", security or "not recorded")
