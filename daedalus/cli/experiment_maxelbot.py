"""``daedalus experiment maxelbot``: Chapter 8 (§8.4) on emulated Maxelbots.

Leader-follower formations (Figs 8.8-8.11: triangular and linear, follower error in cm
over time) and AP-lite's obstacle reflex (Figs 8.12-8.17: raw GP2D12 readings and % motor
power over time) from :mod:`observer.experiments.maxelbot`, in-process on the board
emulator's kinematics (no pty; seconds). Writes ``fig-8.9-triangular.png``,
``fig-8.11-linear.png``, ``fig-8.12-8.17-reflex.png``, ``maxelbot.csv`` and
``maxelbot.md`` (ours beside what the thesis states).
"""

from __future__ import annotations

from pathlib import Path

from daedalus.cli.artifact_opt import add_artifact_option
from daedalus.cli.common import DefaultsHelp, positive_int


def add_parser(kinds) -> None:
    mx = kinds.add_parser("maxelbot", help="Chapter 8: Maxelbot formations and AP-lite reflex "
                          "(emulated)", formatter_class=DefaultsHelp)
    mx.add_argument("--runs", type=positive_int, default=10, help="runs per formation")
    mx.add_argument("--seed", type=int, default=1, help="seed of the runs (noise, start poses)")
    mx.add_argument("--quick", action="store_true",
                    help="small version for tests: 2 runs of 25 s, 3 seeds per halting cell")
    mx.add_argument("--out", type=Path,
                    help="output directory (default runs/experiment-maxelbot-TIME)")
    mx.add_argument("--json", action="store_true", help="print the results as JSON")
    add_artifact_option(mx)
    mx.set_defaults(func=main)


def main(args) -> int:
    from daedalus.cli.study_run import StudyRun
    from observer.experiments.maxelbot_report import write_results

    with StudyRun(args, "maxelbot", pool=False) as run:
        run.say(f"maxelbot: formations ({2 if args.quick else args.runs} runs each) and the "
                "reflex ...")
        res = write_results(run.out, runs=args.runs, seed=args.seed, quick=args.quick)
    result = {"out": res["out"], "seconds": round(run.wall, 1), "files": res["files"],
              "formations": res["formations"], "reflex": res["reflex"],
              "halt_rates": res["halt_rates"]}

    def text() -> str:
        lines = [f"{name}: mean error after settling "
                 + ", ".join(f"F{r['follower']} {r['mean_cm']:.1f} cm" for r in rows)
                 for name, rows in res["formations"].items()]
        ok = [n for n, c in res["reflex"].items() if c["ok"]]
        lines.append(f"reflex as the thesis describes: {', '.join(ok) or 'none'} "
                     f"of {', '.join(res['reflex'])}")
        lines.append(f"done in {run.wall:.0f} s; table in {Path(res['out']) / 'maxelbot.md'}")
        return "\n".join(lines)

    return run.finish(result, text, runs=args.runs, seed=args.seed, quick=bool(args.quick))
