"""``daedalus report``: a real record from a short batch-engine run, no network.

The record is written with ``world.record.RecordWriter`` and the same frame fields as
``world.process.World._header`` / ``_record_tick``; the report's metrics must equal
``observer.metrics.from_record`` and an ``Accumulator`` fed from the same engine steps.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import time
from pathlib import Path

import numpy as np
import pytest

from agents import params
from agents.protocol.messages import f8, i4
from daedalus import __version__
from observer.metrics import Accumulator, from_record
from observer.report import ReportError, make_report
from world import record, scenario
from world.engine import BatchEngine

PICTURES = ("snapshots", "trajectories", "timeline", "survivors", "exchanges")


def write_run(run_dir: Path, seed: int = 3, robots: int = 12, steps: int = 60, name="corridor",
              exchanges: bool = True):
    """Step a batch engine to the end, recording it like the world does.

    Returns ``(record path, Accumulator metrics, header size in bytes, exchanges written)``.
    """
    sc = scenario.load(name, robots_count=robots, world_steps=steps)
    rules = params.load("lj")
    eng = BatchEngine(sc, [seed], rules)
    lay, n = eng.layouts[0], eng.N
    gen = np.random.default_rng(seed)
    acc = Accumulator(1, n)
    joined = np.ones(n, bool)
    path = run_dir / "record.dmr"
    sent = 0
    with record.RecordWriter(path) as w:
        w.write({"t": "header", "v": 1, "daedalus": __version__, "run": run_dir.name,
                 "scenario": sc.to_dict(), "seed": seed, "n": n, "dim": eng.D,
                 "obstacles": f8(lay.obstacles), "radii": f8(lay.radii), "goals": f8(lay.goals),
                 "start": f8(lay.start), "rules": f8(np.broadcast_to(rules, (n, rules.size))),
                 "created": time.time(), "pid": os.getpid(), "mode": "lockstep"})
        w.flush()
        head = path.stat().st_size
        for k in range(n):
            w.write({"t": "event", "tick": 0, "kind": "join", "id": k, "wall": time.time()})
        while not eng.done.all():
            live = ~eng.done
            res = eng.step()
            acc.update(res.tick, res.lcc, res.at_goal, res.inside, live, res.closed)
            if res.tick == 20:
                joined[5] = False
                w.write({"t": "event", "tick": res.tick, "kind": "death", "id": 5,
                         "wall": time.time()})
            if res.tick == 30:
                joined[5] = True
                w.write({"t": "event", "tick": res.tick, "kind": "rejoin", "id": 5,
                         "wall": time.time()})
            ex = []
            if exchanges and res.tick % 7 == 0:
                ex = [[int(s), int((s + 1 + res.tick % 3) % n), "rules"] for s in (0, 3, 3, 8)]
                sent += len(ex)
            flags = (res.inside[0] * 1 | res.hit[0] * 2 | res.at_goal[0] * 4 | res.active[0] * 8
                     | eng.damaged[0] * 16 | joined * 32).astype(np.uint8)
            w.write({"t": "tick", "tick": eng.tick, "pos": f8(eng.pos[0]), "vel": f8(eng.vel[0]),
                     "flags": flags.tobytes(), "stage": i4(eng.stage[0]), "lcc": int(res.lcc[0]),
                     "closed": [[int(s), int(v), int(d)] for _, s, v, d in res.closed],
                     "commands": int(joined.sum()), "exchanges": ex,
                     "w": f8(gen.uniform(0, 1, n)), "mu": f8(np.full(n, 0.05)),
                     "rv": i4(np.arange(n) % 3), "stuck": (gen.uniform(size=n) < 0.1)
                     .astype(np.uint8).tobytes()})
        w.write({"t": "end", "tick": eng.tick, "state": "ended", "reason": "", "joins": n,
                 "rejoins": 1, "deaths": 1, "coasted": 0, "late": 0, "invalid": {},
                 "agents_alive": n})
    return path, acc.results()[0], head, sent


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs") / "corridor-run"
    d.mkdir()
    path, metrics, head, sent = write_run(d)
    return d, path, metrics, head, sent


def _same_metrics(rep: dict, m) -> None:
    for key, value in m.summary().items():
        assert rep[key] == value, key


def test_report_metrics_and_pictures(run):
    d, path, metrics, _, sent = run
    rep = make_report(d)
    rec = record.read(d)
    _same_metrics(rep, from_record(rec))
    _same_metrics(rep, metrics)
    assert rep["tick_frames"] == len(rec.ticks) == metrics.ticks
    assert (rep["joins"], rep["rejoins"], rep["deaths"]) == (12, 1, 1)
    assert rep["exchanges"] == sent > 0
    assert rep["torn"] is False and rep["ended"] is True
    assert metrics.survivors, "the corridor run should close at least one stage"
    for name in PICTURES:
        p = Path(rep["pictures"][name])
        assert p.is_file() and p.stat().st_size > 5000, name
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = d / "report"
    saved = json.loads((out / "summary.json").read_text())
    _same_metrics(saved, metrics)
    md = (out / "report.md").read_text()
    for name in PICTURES:
        assert f"{name}.png" in md


def test_snapshot_ticks_and_no_exchanges(tmp_path):
    d = tmp_path / "quiet"
    d.mkdir()
    write_run(d, seed=5, robots=8, steps=25, name="field", exchanges=False)
    rep = make_report(d, tmp_path / "out", snapshots=[0, 10, 999])
    assert rep["exchanges"] == 0
    assert rep["out_dir"] == str(tmp_path / "out")
    assert Path(rep["pictures"]["exchanges"]).stat().st_size > 5000
    assert Path(rep["pictures"]["snapshots"]).stat().st_size > 5000


def test_torn_record_reports_up_to_the_tear(run, tmp_path):
    d, path, _, head, _ = run
    data = path.read_bytes()
    rnd = random.Random(7)
    for _ in range(2):
        cut = rnd.randrange(head + 1, len(data) - 1)
        torn = tmp_path / f"torn-{cut}"
        torn.mkdir()
        (torn / "record.dmr").write_bytes(data[:cut])
        rec = record.read(torn)
        rep = make_report(torn)
        _same_metrics(rep, from_record(rec))
        assert rep["tick_frames"] == len(rec.ticks)
        assert rep["torn"] == rec.torn
        assert rep["ended"] is False
        assert "torn" in (torn / "report" / "report.md").read_text() or not rec.torn
        for p in rep["pictures"].values():
            assert Path(p).stat().st_size > 5000


def test_header_only_record(run, tmp_path):
    _, path, _, head, _ = run
    d = tmp_path / "empty"
    d.mkdir()
    (d / "record.dmr").write_bytes(path.read_bytes()[:head] + b"\x05\x00")
    rep = make_report(d)
    assert rep["tick_frames"] == 0 and rep["ticks"] == 0 and rep["torn"] is True
    assert "survivors" not in rep["pictures"]
    assert all(Path(p).is_file() for p in rep["pictures"].values())


def test_missing_or_broken_record_is_a_report_error(run, tmp_path):
    with pytest.raises(ReportError, match="no run record"):
        make_report(tmp_path)
    _, path, _, head, _ = run
    (tmp_path / "record.dmr").write_bytes(path.read_bytes()[: head // 2])
    with pytest.raises(ReportError):
        make_report(tmp_path)


def test_cli(run, tmp_path, capsys):
    from daedalus.cli import report as cli
    from daedalus.cli.main import UserError

    parser = argparse.ArgumentParser()
    cli.add_parser(parser.add_subparsers(dest="command"))
    d = run[0]
    args = parser.parse_args(["report", str(d), "--out", str(tmp_path / "o"), "--ticks",
                              "0,30,60", "--json"])
    assert args.ticks == [0, 30, 60]
    assert args.func(args) == 0
    out = json.loads(capsys.readouterr().out)
    _same_metrics(out, run[2])
    assert (tmp_path / "o" / "summary.json").is_file()
    args = parser.parse_args(["report", str(d), "--out", str(tmp_path / "p")])
    assert cli.main(args) == 0
    assert "report.md" in capsys.readouterr().out
    with pytest.raises(UserError, match="no run record"):
        cli.main(parser.parse_args(["report", str(tmp_path / "nowhere")]))
    with pytest.raises(SystemExit):
        parser.parse_args(["report", str(d), "--ticks", "a,b"])
