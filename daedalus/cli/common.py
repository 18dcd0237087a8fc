"""Option helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import json
import sys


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


def add_scenario_options(p: argparse.ArgumentParser, default: str = "field") -> None:
    p.add_argument("--scenario", default=default,
                   help=f"built-in scenario name or a .toml file (default: {default})")
    p.add_argument("--law", choices=["lj", "newtonian"], help="force law (default: the scenario's)")
    p.add_argument("--rules", help="parameter set: 'default', a shipped name or a JSON file")
    p.add_argument("--robots", type=positive_int, help="number of robots")
    p.add_argument("--obstacles", type=non_negative_int, help="obstacles per stage")
    p.add_argument("--steps", type=positive_int, help="steps allowed per stage")
    p.add_argument("--safety-zone", action="store_true", default=None,
                   help="obstacles sensed from Ro + 25, fmax repulsion inside Ro + 10")
    p.add_argument("--occlusion", action=argparse.BooleanOptionalAction, default=None,
                   help="obstructed perception on/off (default: the scenario's)")


def scenario_from_args(args):
    from world import scenario

    over = {}
    for opt, key in [("law", "controller_law"), ("rules", "controller_rules"),
                     ("robots", "robots_count"), ("obstacles", "obstacles_count"),
                     ("steps", "world_steps"), ("safety_zone", "obstacles_safety_zone"),
                     ("occlusion", "obstacles_occlusion"), ("seed", "world_seed")]:
        value = getattr(args, opt, None)
        if value is not None:
            over[key] = value
    return scenario.load(args.scenario, **over)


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


def open_client_session(args):
    """A Zenoh client session to ``args.connect`` (default loopback) with the shared
    Zenoh options (config file, user, password); user mistakes become ``UserError``."""
    import zenoh

    from agents.protocol.transport import check_endpoint, zenoh_config
    from daedalus.cli.agent import _zenoh_kwargs
    from daedalus.cli.main import UserError

    connect = args.connect or "tcp/127.0.0.1:7447"
    try:
        check_endpoint(connect)
        cfg = zenoh_config("client", connect=[connect], **_zenoh_kwargs(args))
    except ValueError as exc:
        raise UserError(str(exc)) from None
    try:
        return zenoh.open(cfg)
    except Exception as exc:  # zenoh raises its own error type for unreachable routers
        raise UserError(f"cannot reach the router at {connect}: {exc}") from None
