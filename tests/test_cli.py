"""The ``daedalus`` command line: JSON keys, bad arguments."""

from __future__ import annotations

import json
import subprocess
import sys


def daedalus(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "daedalus", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_batch_json_has_the_four_metrics():
    proc = daedalus("batch", "--runs", "3", "--steps", "300", "--seed", "2", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    for key in ("collisions", "connectivity", "reachability", "time_to_goal", "runs"):
        assert key in out
    assert out["runs"] == 3
    assert 0.0 <= out["reachability"] <= 100.0


def test_bad_arguments_exit_2_without_traceback():
    for args in (["batch", "--runs", "0"], ["batch", "--law", "gravity"],
                 ["batch", "--scenario", "nowhere"], ["batch", "--rules", "/no/such.json"]):
        proc = daedalus(*args)
        assert proc.returncode == 2, (args, proc.stderr)
        assert "Traceback" not in proc.stderr


def test_a_bad_sort_column_exits_2_in_one_line_before_anything_runs(tmp_path):
    """observe and replay check --sort when parsing (it used to raise in the dashboard),
    before looking for a world or reading the record."""
    for args in (["observe", "--sort", "BAD", "--timeout", "30"],
                 ["replay", str(tmp_path / "no-run"), "--sort", "BAD"]):
        proc = daedalus(*args, timeout=60)
        assert proc.returncode == 2, (args, proc.stderr)
        assert "Traceback" not in proc.stderr
        assert "--sort: invalid choice: 'BAD'" in proc.stderr.splitlines()[-1], proc.stderr


def test_experiment_online_quick_takes_runs_from_the_command_line(tmp_path):
    """--quick sets 2 runs, 20 robots and 300 steps; --runs overrides it (as --robots and
    --steps do) instead of being ignored."""
    out = tmp_path / "q"
    proc = daedalus("experiment", "online", "--quick", "--runs", "1", "--figure", "6.3",
                    "--workers", "1", "--out", str(out), "--json")
    assert proc.returncode == 0, proc.stderr
    curves = json.loads((out / "online.json").read_text())["6.3"]
    assert [(c["runs"], c["robots"]) for c in curves] == [(1, 20)]


def test_experiment_online_distributed_refuses_a_pool(tmp_path):
    for extra in (["--workers", "2"], ["--dask", "tcp://127.0.0.1:1"]):
        proc = daedalus("experiment", "online", "--distributed", "--quick", *extra,
                        "--out", str(tmp_path / "d"))
        assert proc.returncode == 2, (extra, proc.stderr)
        assert "Traceback" not in proc.stderr
        assert proc.stderr.strip().count("\n") == 0, proc.stderr  # one line
    assert not (tmp_path / "d").exists()  # refused before the output directory is made


def test_a_scenario_seed_is_the_run_seed_unless_seed_is_given(tmp_path):
    """``[world] seed = 7`` runs as ``--seed 7`` does, unlike seed 1; ``--seed`` wins."""
    import numpy as np

    from daedalus.cli.main import build_parser
    from daedalus.cli.worldopts import scenario_of, world_options
    from world.engine import BatchEngine

    base = "[world]\nkind = \"field\"\nsteps = 30\nseed = {}\n[robots]\ncount = 6\n" \
           "[obstacles]\ncount = 8\n"
    seven, one = tmp_path / "seven.toml", tmp_path / "one.toml"
    seven.write_text(base.format(7))
    one.write_text(base.format(1))

    def run(*argv):
        args = build_parser().parse_args(["world", *argv])
        sc = scenario_of(args, args.robots)
        o = world_options(args, sc, expected=0, run_dir=None)
        eng = BatchEngine(sc, [o.seed], o.rules[None], mode="reference")
        for _ in range(5):
            eng.step()
        return args.seed, o.seed, eng.obstacles[0].copy(), eng.pos[0].copy()

    def same(a, b):
        return a[:2] == b[:2] and all(np.array_equal(x, y) for x, y in zip(a[2:], b[2:]))

    from_file = run("--scenario", str(seven))
    assert from_file[0] == 7
    assert same(from_file, run("--scenario", str(one), "--seed", "7"))
    assert not same(from_file, run("--scenario", str(one)))
    assert same(run("--scenario", str(seven), "--seed", "1"), run("--scenario", str(one)))


def test_batch_takes_the_scenario_seed_unless_seed_is_given(tmp_path):
    """`[world] seed` is the run seed of `daedalus batch` when --seed is not given."""
    import re
    from pathlib import Path

    import world

    text = (Path(world.__file__).parent / "scenarios" / "field.toml").read_text()
    body = re.sub(r"(?m)^seed\s*=.*$", "", text).replace("[world]", "[world]\nseed = 7", 1)
    path = tmp_path / "seven.toml"
    path.write_text(body)
    common = ("batch", "--runs", "2", "--steps", "150", "--robots", "10", "--json")
    by_file = json.loads(daedalus(*common, "--scenario", str(path)).stdout)
    by_flag = json.loads(daedalus(*common, "--scenario", "field", "--seed", "7").stdout)
    flag_wins = json.loads(daedalus(*common, "--scenario", str(path), "--seed", "1").stdout)
    by_one = json.loads(daedalus(*common, "--scenario", "field", "--seed", "1").stdout)
    assert by_file["seed"] == 7 and flag_wins["seed"] == 1
    assert by_file["spread"] == by_flag["spread"]
    assert flag_wins["spread"] == by_one["spread"]
    assert by_file["spread"] != by_one["spread"]


def test_a_reader_that_went_away_ends_the_output_quietly():
    """``daedalus ... | head``: when the pipe's reader is gone, the command stops with
    exit code 141 (as a shell reports a SIGPIPE) and no traceback; --help (argparse
    drops what it cannot print) with no traceback either."""
    import os

    for args in (["tables", "--check"], ["--help"]):
        read_end, write_end = os.pipe()
        os.close(read_end)  # the reader is gone before the first line
        try:
            out = subprocess.run([sys.executable, "-m", "daedalus", *args], stdout=write_end,
                                 stderr=subprocess.PIPE, text=True, timeout=120)
        finally:
            os.close(write_end)
        assert out.returncode == (0 if args == ["--help"] else 141), (
            args, out.returncode, out.stderr[-2000:])
        assert "Traceback" not in out.stderr and "Exception ignored" not in out.stderr, (
            args, out.stderr[-2000:])
