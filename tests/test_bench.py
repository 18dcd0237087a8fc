"""``daedalus bench`` at tiny sizes, its artifacts, and ``daedalus tables``."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from daedalus import artifacts, tables

PROVENANCE = {"command", "commit", "dirty", "date", "nproc", "loadavg", "python", "daedalus",
              "seconds"}


def _daedalus(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "daedalus", *args], capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="module")
def engine_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("bench") / "bench-engine.json"
    out = _daedalus("bench", "engine", "--envs", "2", "--steps", "30", "--ref-steps", "10",
                    "--scale-steps", "5", "--scale", "200,400", "--busy-window", "0.01",
                    "--json", "--artifact", str(path))
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout), path, out.stderr


def test_bench_engine_beside_a_busy_core(engine_run):
    """Auto against the one-thread fused step, quiet and beside the bench's busy loop, on
    each scale lattice and the field's batch; the three sides end on the same positions."""
    res, _, err = engine_run
    load = res["beside_load"]
    assert [r["what"] for r in load["rows"]] == ["lattice of 200", "lattice of 400",
                                                 "field, 2 environments"]
    for row in load["rows"]:
        for side in ("quiet", "busy"):
            r = row[side]
            assert r["identical"] is True and r["steps"] >= 20
            assert min(r["fused_steps_per_s"], r["auto_steps_per_s"],
                       r["forced_steps_per_s"]) > 0
            assert len(r["auto_kept"]) == 3 == len(r["auto_repeats"])
    lattice = load["rows"][0]["quiet"]  # 200 robots: below the wide step's size
    assert lattice["auto_kept"] == ["the fused step"] * 3
    assert "beside a busy core" in err
    assert "busy loop on core" in "\n".join(tables._engine(res))


def test_bench_engine_tiny(engine_run):
    res, path, err = engine_run
    assert res["envs"] == 2 and res["steps"] == 30 and res["window_steps"] == 10
    assert res["repeats"] == 3 and "best of 3" in res["timing"] and "best of 3" in err
    for key in ("robot_steps_per_s", "window_robot_steps_per_s",
                "reference_robot_steps_per_s", "ratio"):
        assert res[key] > 0, key
    assert res["reference_identical"] is True
    assert len(res["kernel_repeats"]) == 3 and len(res["reference_repeats"]) == 3
    for k in res["kernel_repeats"]:
        assert k["live"] and k["window"]["live_steps"] == 10 and k["rest"]["live_steps"] == 20
        assert k["window"]["mean_displacement"] > 0 and k["rest"]["last_step_displacement"] > 0
    assert all(c["live"] and c["live_steps"] == 10 for c in res["reference_repeats"])
    every = res["all_threads"]  # the same field on every numba thread, beside one thread
    assert every["threads"] >= 1 and every["robot_steps_per_s"] > 0 and every["live"]
    assert every["vs_beside"] > 0 and len(every["repeats"]) == 3
    assert [s["robots"] for s in res["scale"]] == [200, 400]
    for s in res["scale"]:
        assert s["robot_steps_per_s"] > 0 and s["live"] and len(s["repeats"]) == 3
        assert all(c["live_steps"] == 5 and c["last_step_displacement"] > 0
                   for c in s["repeats"])
    assert res["live"] is True
    doc = artifacts.read(path)
    assert doc["artifact"] == "bench-engine" and doc["raw"] == res
    assert PROVENANCE <= doc["provenance"].keys()
    assert doc["provenance"]["command"].startswith("daedalus bench engine --envs 2")


@pytest.mark.parametrize("args", [["scale", "--counts", "0,2"], ["distributed", "--counts", "x"],
                                  ["engine", "--scale", "100,-5"], ["scale", "--counts", ""]])
def test_bench_rejects_bad_counts_in_one_line(args):
    out = _daedalus("bench", *args, timeout=60)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "positive integers" in out.stderr


@pytest.mark.parametrize("args,says", [([], "give --against REV"),
                                       (["--against", "no-such-rev"], "no-such-rev")])
def test_bench_kernel_needs_a_commit_it_can_read(args, says):
    out = _daedalus("bench", "kernel", *args, timeout=60)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and says in out.stderr, out.stderr


@pytest.mark.integration
def test_bench_distributed_has_every_floor(tmp_path):
    path = tmp_path / "d.json"
    out = _daedalus("bench", "distributed", "--counts", "3", "--ticks", "20", "--repeats", "1",
                    "--json", "--artifact", str(path))
    assert out.returncode == 0, out.stderr[-2000:]
    (row,) = json.loads(out.stdout)["runs"]
    assert row["agents"] == 3
    for key in ("ticks_per_s", "bare_ticks_per_s", "echo_asyncio_ticks_per_s",
                "echo_callback_ticks_per_s", "asyncio_tick_ticks_per_s", "agent_rss_mb",
                "secure_ticks_per_s"):
        assert row[key] > 0, key
    assert set(row["ratios"]) == {"full/bare", "full/asyncio_echo", "full/callback_echo",
                                  "callback_tick/asyncio_tick", "hosts/callback_echo",
                                  "secure/open"}
    assert row["world_serial_ms"]["total"] > 0
    costs = row["costs"]
    assert costs["robots"] == 3 and costs["world_ms"]["serial_total"] > 0
    assert set(costs["agent_us_per_robot"]) == {"perception_decode", "perception_decode_columnar",
                                                "mind", "action_encode"}
    assert {"perception_encode_columnar", "action_decode_columnar"} <= set(costs["world_ms"])
    assert row["ratios"]["full/bare"] == pytest.approx(row["ticks_per_s"] /
                                                       row["bare_ticks_per_s"])
    assert {len(v) for v in row["samples"].values()} == {1}
    # one round: the round-by-round ratio is that round's, the ratio of medians too
    paired = row["paired_ratios"]
    assert set(paired) == {"full/callback_echo", "secure/open"}
    for key, p in paired.items():
        assert p["rounds"] == [pytest.approx(row["ratios"][key])] and p["se"] is None, key
    assert artifacts.read(path)["artifact"] == "bench-distributed"


def test_per_round_ratios_pair_each_round_with_its_neighbour():
    from daedalus.bench.distributed import per_round

    p = per_round([60.0, 90.0, 30.0], [200.0, 150.0, 100.0])
    assert p["rounds"] == pytest.approx([0.3, 0.6, 0.3])
    assert p["median"] == pytest.approx(0.3) and p["mean"] == pytest.approx(0.4)
    assert p["se"] == pytest.approx(np.std([0.3, 0.6, 0.3], ddof=1) / np.sqrt(3))
    assert per_round([1.0], [4.0])["se"] is None
    with pytest.raises(ValueError, match="equal"):
        per_round([1.0, 2.0], [1.0])


@pytest.mark.integration
def test_bench_scale_runs_exactly_the_counts_given():
    out = _daedalus("bench", "scale", "--robots", "2,5", "--per-process", "2", "--ticks", "20",
                    "--json")
    assert out.returncode == 0, out.stderr[-2000:]
    rows = json.loads(out.stdout)["runs"]
    assert [(r["robots"], r["processes"]) for r in rows] == [(2, 1), (5, 3)]
    for r in rows:
        assert r["ticks_done"] == 20 and r["complete_ticks"] == 20, r
        for key in ("ticks_per_s", "batch_ticks_per_s", "world_serial_ms_p50",
                    "rss_mb_per_robot"):
            assert r[key] > 0, key


@pytest.mark.parametrize("args, says", [
    (["--robots", "2", "--counts", "2"], "the same option"),
    (["--rate", "0"], "--rate"), (["--scenario", "nowhere"], "nowhere"),
    (["--per-process", "0"], "per-process")])
def test_bench_scale_rejects_bad_options_in_one_line(args, says):
    out = _daedalus("bench", "scale", *args, timeout=60)
    assert out.returncode == 2
    assert says in out.stderr.strip().splitlines()[-1], out.stderr  # the error, one line


# ------------------------------------------------------------------------ tables
def _readme(tmp_path):
    names = [b.name for b in tables.BLOCKS] + ["evolution"]
    text = "# x\n\n## Performance (measured here)\n\n" + "".join(
        f"<!-- tables:begin {n} -->\nstale 1.23\n<!-- tables:end {n} -->\n\n" for n in names)
    path = tmp_path / "README.md"
    path.write_text(text)
    return path


def test_tables_regenerate_then_check(engine_run, tmp_path):
    _, art, _ = engine_run
    readme = _readme(tmp_path)
    base = ["tables", "--readme", str(readme), "--artifacts", str(art.parent)]
    out = _daedalus(*base, "--check", timeout=60)
    assert out.returncode == 1 and "block 'engine' differs" in out.stderr
    assert _daedalus(*base, timeout=60).returncode == 0
    text = readme.read_text()
    assert f"From `{art}`" in text and "daedalus bench engine --envs 2" in text
    assert "Not measured yet: run `daedalus bench distributed" in text  # no such file there
    assert "not recorded" in text  # the evolved sets carry no commit nor date
    assert _daedalus(*base, "--check", timeout=60).returncode == 0
    rate = f"{json.loads(art.read_text())['raw']['robot_steps_per_s']:,.0f}"
    assert rate in text
    readme.write_text(text.replace(rate, "1" + rate, 1))
    out = _daedalus(*base, "--check", timeout=60)
    assert out.returncode == 1 and "'engine'" in out.stderr and "'scale'" not in out.stderr


def test_generated_numbers_are_found_in_their_artifacts(engine_run, tmp_path):
    from tests.traceability import check_doc

    _, art, _ = engine_run
    readme = _readme(tmp_path)
    readme.write_text(tables.render(readme.read_text(), tables.generate(art.parent)))
    assert check_doc(readme, {"none": set()}) == []


def test_tables_need_their_markers(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# no markers\n")
    out = _daedalus("tables", "--readme", str(readme), timeout=60)
    assert out.returncode == 2 and "lacks the markers" in out.stderr
    assert out.stderr.count("\n") == 1


def test_readme_tables_match_the_artifacts():
    out = _daedalus("tables", "--check", timeout=60)
    assert out.returncode == 0, out.stderr


def test_the_busy_loop_ends_with_its_parent(tmp_path):
    """A bench killed outright (kill -9) leaves no busy loop behind."""
    import os
    import select
    import signal

    script = tmp_path / "parent.py"
    script.write_text("import sys\nfrom daedalus.bench.engine_busy import busy_core\n"
                      "with busy_core() as p:\n    print(p.pid, flush=True)\n"
                      "    sys.stdin.readline()  # held until killed\n")
    parent = subprocess.Popen([sys.executable, str(script)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    ended = os.pidfd_open(child)  # readable once the loop has ended
    try:
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(timeout=10)
        if not select.select([ended], [], [], 10.0)[0]:
            os.kill(child, signal.SIGKILL)
            raise AssertionError("the busy loop outlived its parent")
    finally:
        os.close(ended)
        parent.stdin.close()


def test_thread_cpu_is_counted_to_the_nanosecond():
    """The per-thread CPU of bench distributed comes from schedstat (ns), not from the
    thread's 10-ms clock ticks (stat), which miscounted a short window by up to a tick
    per thread: a thread that spins 35 ms is counted as its own clock says."""
    import os
    import threading
    import time

    from daedalus.bench.distributed import _threads_cpu_s

    done, stop, spent = threading.Event(), threading.Event(), []

    def spin() -> None:
        tid = threading.get_native_id()
        with open(f"/proc/self/task/{tid}/comm", "w") as f:  # its name in the sample
            f.write("cpuprobe")
        t0 = time.thread_time()
        while time.thread_time() - t0 < 0.035:
            pass
        spent.append(time.thread_time())  # its whole life's CPU, as schedstat counts it
        done.set()
        stop.wait(10)

    worker = threading.Thread(target=spin)
    worker.start()
    try:
        assert done.wait(20)
        counted = _threads_cpu_s(os.getpid()).get("cpuprobe")
    finally:
        stop.set()
        worker.join(10)
    assert counted == pytest.approx(spent[0], abs=0.002)
