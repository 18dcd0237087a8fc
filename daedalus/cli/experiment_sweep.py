"""``daedalus experiment online --sweep NAME``: one study per value of a silent parameter.

The values are ``observer.experiments.sweeps``' (written once there); each value is an
ordinary run of the same command with ``--learner-set FIELD=VALUE`` added, in its own
folder and artifact (``{value}`` in ``--out`` and ``--artifact``), so a sweep's artifacts
equal the ones its values' single commands write, row for row. The artifact of a value
records the sweep it belongs to (``raw.sweep``: name, field, value).
"""

from __future__ import annotations

import copy
import sys
import time
from pathlib import Path

from daedalus.cli.common import print_json
from daedalus.cli.errors import UserError
from observer.experiments.sweeps import BY_NAME

PLACEHOLDER = "{value}"


def _filled(path: Path | None, value: str) -> Path | None:
    return None if path is None else Path(str(path).replace(PLACEHOLDER, value))


def check_sweep(args) -> tuple[str, tuple, bool]:
    """The sweep's (field, values, integer), after checking the command line: every
    value needs a folder and an artifact of its own, and the swept field is the
    sweep's to set."""
    field, values, integer = BY_NAME[args.sweep]
    for opt in ("out", "artifact"):
        given = getattr(args, opt, None)
        if given is not None and PLACEHOLDER not in str(given):
            raise UserError(f"--sweep {args.sweep} writes one {opt} per value: put "
                            f"{PLACEHOLDER} in --{opt}, e.g. --{opt} "
                            f"runs/sweep-{args.sweep}-{PLACEHOLDER}"
                            f"{'.json' if opt == 'artifact' else ''}")
    if args.out is None:
        args.out = Path("runs") / (f"experiment-online-{time.strftime('%Y%m%d-%H%M%S')}-"
                                   f"sweep-{args.sweep}-{PLACEHOLDER}")
    if any(s.partition("=")[0].strip() == field for s in args.learner_set):
        raise UserError(f"--sweep {args.sweep} sets {field} itself: drop --learner-set "
                        f"{field}=...")
    if args.distributed:
        raise UserError("--sweep runs the batch engine: drop --distributed")
    return field, values, integer


def run_sweep(args, run_one) -> int:
    """Run ``run_one`` (the single study's main) once per value of ``args.sweep``; the
    exit code (the first value's that failed, else 0). ``--json``: one document with
    every value's result, printed at the end."""
    field, values, _integer = check_sweep(args)
    results = []
    for i, value in enumerate(values):
        text = f"{value:g}"
        one = copy.copy(args)
        one.sweep = None
        one.learner_set = [*args.learner_set, f"{field}={text}"]
        one.out, one.artifact = _filled(args.out, text), _filled(args.artifact, text)
        one.sweep_value = {"name": args.sweep, "field": field, "value": value}
        one.started = time.monotonic()  # each value's artifact gives its own seconds
        one.collect = results if args.json else None
        print(f"sweep {args.sweep}: {field} = {text} ({i + 1} of {len(values)}) -> "
              f"{one.out}", file=sys.stderr, flush=True)
        code = run_one(one)
        if code:
            return code
    if args.json:
        print_json({"sweep": args.sweep, "field": field, "values": list(values),
                    "results": results})
    return 0
