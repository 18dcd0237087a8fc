"""``daedalus bench``: benchmarks that compare side by side in one run.

``--artifact PATH`` writes the result (the ``--json`` object) with its provenance to
PATH (daedalus/artifacts.py); README.md's performance tables are generated from these
files by ``daedalus tables``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

from daedalus.cli.artifact_opt import add_artifact_option, write_artifact
from daedalus.cli.common import positive_int, print_json
from daedalus.cli.errors import UserError

DEFAULT_COUNTS = {"distributed": "20,60,100", "scale": "1000", "start": "4,60"}
DEFAULT_TICKS = {"distributed": 300, "scale": 300, "start": 20}
DEFAULT_SCALE = "1000,3000,10000"
KINDS = {"engine": "bench-engine", "kernel": "bench-kernel", "distributed": "bench-distributed",
         "scale": "bench-scale", "start": "bench-start", "tests": "test-suite",
         "evaluation": "bench-evaluation", "first-hour": "first-hour"}


def add_parser(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks (engine: batch kernel vs reference mind step)")
    p.add_argument("what", choices=list(KINDS),
                   help="what to measure (kernel: this tree's fused step against the one "
                        "of --against REV, paired in one process; evaluation: one corridor "
                        "evaluation's cost and the thesis-shaped EA budget that fits an "
                        "hour; start: command to first "
                        "tick of daedalus run, on "
                        "an empty numba cache and on a filled one; tests: the README's test "
                        "command on a fresh clone of HEAD, a quarter of an hour; first-hour: "
                        "docs/first-hour.md's commands as printed, timed)")
    p.add_argument("--counts", default=None,
                   help="distributed, scale, start: agent counts (default: distributed "
                        f"{DEFAULT_COUNTS['distributed']}, scale {DEFAULT_COUNTS['scale']}, "
                        f"start {DEFAULT_COUNTS['start']})")
    p.add_argument("--robots", default=None,
                   help="scale: robot counts (the same as --counts; default "
                        f"{DEFAULT_COUNTS['scale']})")
    p.add_argument("--per-process", default=None, metavar="K",
                   help="scale: robots per agent process, or several values to compare, "
                        "e.g. 50,100,250 (default 100)")
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="scale: real time at HZ ticks/s (default: lockstep, as fast as it goes)")
    p.add_argument("--scenario", default="swarm", help="scale: the world (default swarm)")
    p.add_argument("--nice", type=int, default=0, metavar="N",
                   help="scale: lower the agent processes' CPU priority by N, the world's "
                        "unchanged (default 0)")
    p.add_argument("--ticks", type=positive_int, default=None,
                   help="distributed, scale, start: ticks per run (default: "
                        f"{DEFAULT_TICKS['distributed']}; start {DEFAULT_TICKS['start']})")
    p.add_argument("--envs", type=positive_int, default=20, help="environments in the batch")
    p.add_argument("--steps", type=positive_int, default=2000, help="steps of the training world")
    p.add_argument("--ref-steps", type=positive_int, default=100,
                   help="steps over which the reference is timed (same window for the kernel)")
    p.add_argument("--scale", default=DEFAULT_SCALE,
                   help=f"engine: robot counts of the scale rows (default {DEFAULT_SCALE})")
    p.add_argument("--scale-steps", type=positive_int, default=50, help="steps of the scale runs")
    p.add_argument("--busy-window", type=float, default=2.0, metavar="SECONDS",
                   help="engine: seconds of quiet stepping per window of the rows beside a "
                        "busy core, the engine's own choice of step against the one-thread "
                        "fused step (0: no such rows)")
    p.add_argument("--threads", type=positive_int, default=1, help="numba threads")
    p.add_argument("--repeats", type=positive_int, default=None,
                   help="repetitions (engine: best of 3, both sides; distributed, start: "
                        "median of 2 alternated rounds)")
    p.add_argument("--against", default=None, metavar="REV",
                   help="kernel: the git commit (or tag, branch) whose world/kernel/*.py to "
                        "time beside this tree's")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_artifact_option(p)
    p.add_argument("--netns", action="store_true",
                   help="scale: three hosts made of network namespaces (needs root): the "
                        "world on one, the agents spread over the other two")
    p.add_argument("--inner-host", default=None, help=argparse.SUPPRESS)
    p.add_argument("--agent-netns", default=None, help=argparse.SUPPRESS)
    p.set_defaults(func=main)


def parse_counts(text: str, flag: str) -> list[int]:
    """``"20,60,100"`` -> ``[20, 60, 100]``; anything else is a one-line UserError."""
    try:
        counts = [int(c) for c in text.split(",")]
    except ValueError:
        counts = []
    if not counts or any(c < 1 for c in counts):
        raise UserError(f"{flag} {text!r}: expected positive integers separated by commas, "
                        "e.g. 20,60,100")
    return counts


def _given(counts: str | None, what: str) -> str:
    return DEFAULT_COUNTS[what] if counts is None else counts


def _check_scenario(name: str) -> None:
    from world import scenario

    try:
        scenario.load(name)
    except scenario.ScenarioError as exc:
        raise UserError(str(exc)) from None


def main(args) -> int:
    from daedalus.bench.echo_floor import EchoFloorError

    report = (lambda s: print(s, file=sys.stderr, flush=True)) if args.json else print
    kind = KINDS[args.what]
    if args.ticks is None:
        args.ticks = DEFAULT_TICKS.get(args.what, 300)
    try:
        if args.what == "engine":
            from daedalus.bench.engine import bench_engine

            out = bench_engine(envs=args.envs, steps=args.steps,
                               ref_steps=min(args.ref_steps, args.steps),
                               scale=parse_counts(args.scale, "--scale"),
                               scale_steps=args.scale_steps, threads=args.threads,
                               repeats=args.repeats or 3, report=report,
                               busy_window=_busy_window(args.busy_window))
        elif args.what == "kernel":
            from daedalus.bench.kernel_rev import RevError, compare

            if not args.against:
                raise UserError("bench kernel: give --against REV (a commit, tag or branch)")
            try:
                out = compare(args.against, envs=args.envs, repeats=args.repeats or 7,
                              report=report)
            except RevError as exc:
                raise UserError(f"bench kernel: {exc}") from None
        elif args.what == "evaluation":
            out = _evaluation(report)
        elif args.what == "tests":
            out = _tests(report)
        elif args.what == "first-hour":
            out = _first_hour(report)
        elif args.what == "start":
            from daedalus.bench.start import bench_start

            counts = parse_counts(_given(args.counts, "start"), "--counts")
            out = bench_start(counts, ticks=args.ticks, repeats=args.repeats or 2,
                              report=report)
        elif args.what == "distributed":
            from daedalus.bench.distributed import bench_distributed

            counts = parse_counts(_given(args.counts, "distributed"), "--counts")
            out = bench_distributed(counts, ticks=args.ticks, repeats=args.repeats or 2,
                                    report=report)
        else:
            from daedalus.bench.scale import DEFAULT_PER_PROCESS, bench_scale

            if args.robots is not None and args.counts is not None:
                raise UserError("--robots and --counts are the same option: give one")
            text = args.robots if args.robots is not None else _given(args.counts, "scale")
            counts = parse_counts(text, "--robots")
            if args.rate is not None and not 0.0 < args.rate <= 1000.0:
                raise UserError(f"--rate {args.rate:g}: expected 0 < HZ <= 1000")
            _check_scenario(args.scenario)
            per = (parse_counts(args.per_process, "--per-process") if args.per_process
                   else [DEFAULT_PER_PROCESS])
            args.per_process = ",".join(map(str, per))
            if args.netns:
                out = _scale_in_namespaces(args, counts)
                kind = "bench-scale-netns"
            else:
                agent_netns = args.agent_netns.split(",") if args.agent_netns else None
                out = bench_scale(counts, per_process=per, ticks=args.ticks,
                                  report=report, host=args.inner_host or "127.0.0.1",
                                  agent_netns=agent_netns, rate=args.rate,
                                  scenario_name=args.scenario, nice=args.nice)
    except EchoFloorError as exc:
        print(f"daedalus bench: error: echo floor: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print_json(out)
    path = write_artifact(args, kind, out)
    if path is not None:
        print(f"artifact: {path}", file=sys.stderr, flush=True)
    if args.what == "tests":  # measured either way; the exit code says whether they passed
        report(f"{out['seconds']:.0f} s in all: {out['counts']}")
        return 0 if out["returncode"] == 0 else 1
    return 0


def _tests(report) -> dict:
    import tempfile
    from pathlib import Path

    from daedalus.bench.suite import bench_tests

    return bench_tests(Path(tempfile.gettempdir()) / "daedalus-bench-tests.log", report)


def _busy_window(seconds: float) -> float:
    if not 0.0 <= seconds <= 60.0:
        raise UserError(f"--busy-window {seconds:g}: expected 0 <= SECONDS <= 60")
    return seconds


def _first_hour(report) -> dict:
    from daedalus.bench.first_hour import WalkError, bench_first_hour

    try:
        return bench_first_hour(report)
    except WalkError as exc:
        raise UserError(f"bench first-hour: {exc}") from None


def _evaluation(report) -> dict:
    from daedalus.bench.evaluation import bench_evaluation

    return bench_evaluation(report=report)


def _scale_in_namespaces(args, counts) -> dict:
    """Build three namespace hosts, run the scale benchmark inside host A with the agents
    on B and C, tear everything down (also on failure or Ctrl-C); the inner run's JSON."""
    import os

    from daedalus.launcher import own_code_env, own_daedalus
    from daedalus.netns import Network, unavailable_reason

    reason = unavailable_reason()
    if reason:
        raise UserError(f"--netns: {reason}")
    # Each count: at most 180 s to join and 600 s to run (daedalus.bench.distributed).
    timeout = 120.0 + 900.0 * len(counts)
    with Network(3) as net:
        a = net["a"]
        cmd = [*own_daedalus(), "bench", "scale", "--robots",
               ",".join(map(str, counts)), "--ticks", str(args.ticks), "--inner-host", a.ip,
               "--per-process", str(args.per_process), "--scenario", args.scenario,
               *(["--rate", str(args.rate)] if args.rate is not None else []),
               "--agent-netns", f"{net['b'].netns},{net['c'].netns}", "--json"]
        print(f"hosts: world on {a.netns} ({a.ip}), agents on {net['b'].netns} and "
              f"{net['c'].netns}", file=sys.stderr, flush=True)
        proc = a.popen(cmd, stdout=subprocess.PIPE, text=True,
                       env=own_code_env(dict(os.environ)))
        try:
            stdout, _ = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate(timeout=30)
            raise UserError(f"--netns: the benchmark inside {a.netns} took over "
                            f"{timeout:.0f} s") from None
    if proc.returncode != 0:
        raise UserError(f"--netns: the benchmark inside {a.netns} exited {proc.returncode}")
    try:
        return json.loads(stdout)
    except ValueError:
        raise UserError(f"--netns: the benchmark inside {a.netns} printed no JSON") from None
