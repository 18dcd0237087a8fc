"""``daedalus bench``: benchmarks that compare side by side in one run."""

from __future__ import annotations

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
        out = bench_scale(counts, ticks=args.ticks, report=report)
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
