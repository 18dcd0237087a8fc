"""``daedalus bench``: benchmarks that compare side by side in one run."""

from __future__ import annotations

import argparse
import sys

from daedalus.cli.common import positive_int, print_json


def add_parser(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks (engine: batch kernel vs reference mind step)")
    p.add_argument("what", choices=["engine", "distributed", "scale"], help="what to measure")
    p.add_argument("--counts", default="20,60,100", help="distributed: agent counts")
    p.add_argument("--ticks", type=positive_int, default=300, help="distributed: ticks per run")
    p.add_argument("--envs", type=positive_int, default=20, help="environments in the batch")
    p.add_argument("--steps", type=positive_int, default=2000, help="steps of the training world")
    p.add_argument("--ref-steps", type=positive_int, default=100,
                   help="steps over which the reference is timed (same window for the kernel)")
    p.add_argument("--scale-steps", type=positive_int, default=50, help="steps of the scale runs")
    p.add_argument("--threads", type=positive_int, default=1, help="numba threads")
    p.add_argument("--repeats", type=positive_int, default=None,
                   help="repetitions (engine: best of 3; distributed: median of 2 pairs)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--netns", action="store_true",
                   help="scale: three hosts made of network namespaces (needs root): the "
                        "world on one, the agents spread over the other two")
    p.add_argument("--inner-host", default=None, help=argparse.SUPPRESS)
    p.add_argument("--agent-netns", default=None, help=argparse.SUPPRESS)
    p.set_defaults(func=main)


def main(args) -> int:
    from daedalus.bench.engine import bench_engine

    report = (lambda s: print(s, file=sys.stderr, flush=True)) if args.json else print
    if args.what == "scale":
        from daedalus.bench.distributed import bench_scale
        from daedalus.cli.main import UserError

        try:
            counts = [int(c) for c in (args.counts if args.counts != "20,60,100"
                                       else "50,100,200").split(",") if c.strip()]
        except ValueError:
            raise UserError(f"--counts {args.counts!r}: expected e.g. 50,100,200") from None
        if args.netns:
            return _scale_in_namespaces(args, counts)
        out = bench_scale(counts, ticks=args.ticks, report=report,
                          host=args.inner_host or "127.0.0.1",
                          agent_netns=args.agent_netns.split(",") if args.agent_netns else None)
        if args.json:
            print_json(out)
        return 0
    if args.what == "distributed":
        from daedalus.bench.distributed import bench_distributed
        from daedalus.cli.main import UserError

        try:
            counts = [int(c) for c in args.counts.split(",") if c.strip()]
        except ValueError:
            raise UserError(f"--counts {args.counts!r}: expected e.g. 20,60,100") from None
        out = bench_distributed(counts, ticks=args.ticks, repeats=args.repeats or 2,
                                report=report)
        if args.json:
            print_json(out)
        return 0
    out = bench_engine(envs=args.envs, steps=args.steps, ref_steps=min(args.ref_steps, args.steps),
                       scale_steps=args.scale_steps, threads=args.threads,
                       repeats=args.repeats or 3, report=report)
    if args.json:
        print_json(out)
    return 0


def _scale_in_namespaces(args, counts) -> int:
    """Build three namespace hosts, run the scale benchmark inside host A with the agents
    on B and C, tear everything down (also on failure or Ctrl-C)."""
    from daedalus.cli.main import UserError
    from daedalus.netns import Network, unavailable_reason

    reason = unavailable_reason()
    if reason:
        raise UserError(f"--netns: {reason}")
    with Network(3) as net:
        a = net["a"]
        cmd = [sys.executable, "-m", "daedalus", "bench", "scale", "--counts",
               ",".join(map(str, counts)), "--ticks", str(args.ticks), "--inner-host", a.ip,
               "--agent-netns", f"{net['b'].netns},{net['c'].netns}"]
        if args.json:
            cmd.append("--json")
        print(f"hosts: world on {a.netns} ({a.ip}), agents on {net['b'].netns} and "
              f"{net['c'].netns}", file=sys.stderr, flush=True)
        return a.popen(cmd).wait()
