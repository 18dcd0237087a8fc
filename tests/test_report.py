"""``daedalus report``: a real record from a short batch-engine run, no network.

The record is written with ``world.record.RecordWriter`` and the same frame fields as
``world.process.World._header`` / ``_record_tick``. ``make_report`` measures the record
(``observer.metrics.from_record``), so comparing it with ``from_record`` proves nothing:
its metrics must equal those the batch engine's ``Accumulator`` computes from the engine
steps themselves (never written, never read back), and the same metrics computed by hand
from those steps; a torn record must equal the Accumulator over the steps before the tear.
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
from agents.law_registry import spec_for
from agents.protocol.messages import f8, i4
from daedalus import __version__
from daedalus.cli.errors import UserError
from observer.metrics import Accumulator, from_record
from observer.report import ReportError, make_report
from world import record, scenario
from world.engine import BatchEngine

PICTURES = ("snapshots", "trajectories", "timeline", "survivors", "exchanges")


def weak_obstacle_rules() -> np.ndarray:
    """The LJ rules evolved under the particle goal with the weakest obstacle force the
    genome allows, so that a short run has collisions and damaged survivors (with the
    shipped rules none collide, and a metric that is 0 in every run cannot tell a right
    record path from a wrong one)."""
    spec = spec_for("lj")
    d = spec.to_dict(params.load("lj", "lj-evolved-particle"))
    d.update(fmax_o=1.0, eps_o=1.0, c_o=1.0)
    return spec.from_dict(d)


def write_run(run_dir: Path, seed: int = 1, robots: int = 12, steps: int = 250, name="field",
              exchanges: bool = True):
    """Step a batch engine to the end, recording it like the world does.

    Returns ``(record path, Accumulator metrics, header size in bytes, exchanges written,
    steps)``; ``steps`` holds each engine step's ``(tick, lcc, at_goal, inside, closed)`` of
    env 0, so the metrics of any prefix can be recomputed without the record.
    """
    # the particle goal these rules were evolved under: the swarm settles short of the
    # goal, so some robots collide and some never arrive (every metric has work to do)
    sc = scenario.load(name, robots_count=robots, world_steps=steps, goal_model="particle")
    rules = weak_obstacle_rules()
    eng = BatchEngine(sc, [seed], rules)
    lay, n = eng.layouts[0], eng.N
    gen = np.random.default_rng(seed)
    acc = Accumulator(1, n)
    joined = np.ones(n, bool)
    path = run_dir / "record.dmr"
    sent = 0
    steps = []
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
            steps.append((res.tick, int(res.lcc[0]), res.at_goal[0].copy(), res.inside[0].copy(),
                          [(s, v, d) for e, s, v, d in res.closed if e == 0]))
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
    return path, acc.results()[0], head, sent, steps


def engine_metrics(steps, n: int):
    """An ``Accumulator`` fed the first ``len(steps)`` engine steps (not the record)."""
    acc = Accumulator(1, n)
    for tick, lcc, at_goal, inside, closed in steps:
        acc.update(tick, np.array([lcc]), at_goal[None], inside[None], np.array([True]),
                   [(0, s, v, d) for s, v, d in closed])
    return acc.results()[0]


def hand_summary(steps, n: int) -> dict:
    """The metrics of ``observer.metrics`` written out from the engine steps, no Accumulator."""
    if not steps:
        return {"collisions": 0, "connectivity": n, "reachability": 0.0, "time_to_goal": None,
                "ticks": 0, "survivors": [], "damaged_survivors": []}
    need = int(np.ceil(0.8 * n - 1e-9))
    reached = [tick for tick, _, at_goal, _, _ in steps if at_goal.sum() >= need]
    return {
        "collisions": int(np.any([inside for *_, inside, _ in steps], axis=0).sum()),
        "connectivity": min(n, *(lcc for _, lcc, *_ in steps)),
        "reachability": 100.0 * int(steps[-1][2].sum()) / n,
        "time_to_goal": reached[0] if reached else None,
        "ticks": steps[-1][0],
        "survivors": [v for *_, closed in steps for _, v, _ in closed],
        "damaged_survivors": [d for *_, closed in steps for _, _, d in closed],
    }


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs") / "field-run"
    d.mkdir()
    path, metrics, head, sent, steps = write_run(d)
    return d, path, metrics, head, sent, steps


def _same_metrics(rep: dict, m) -> None:
    summary = m if isinstance(m, dict) else m.summary()
    for key, value in summary.items():
        assert rep[key] == value, key


def test_report_metrics_and_pictures(run):
    d, path, metrics, _, sent, steps = run
    rep = make_report(d)
    rec = record.read(d)
    _same_metrics(rep, metrics)  # the engine's own Accumulator, not the record
    _same_metrics(rep, hand_summary(steps, rec.n))
    # The series the timeline draws, too.
    m = from_record(rec)
    assert np.array_equal(m.connectivity_series, metrics.connectivity_series)
    assert np.array_equal(m.at_goal_series, metrics.at_goal_series)
    assert rep["tick_frames"] == len(rec.ticks) == metrics.ticks == len(steps)
    # The run is not degenerate: every metric has something to get wrong.
    n = rec.n
    assert 0 < metrics.collisions < n and metrics.connectivity < n, metrics.summary()
    assert 0 < metrics.reachability < 100 and metrics.time_to_goal is not None
    assert 0 < metrics.damaged_survivors[0] < metrics.survivors[0], metrics.summary()
    assert (rep["joins"], rep["rejoins"], rep["deaths"]) == (12, 1, 1)
    assert rep["exchanges"] == sent > 0
    assert rep["torn"] is False and rep["ended"] is True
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
    _, metrics, _, _, steps = write_run(d, seed=1, robots=8, steps=150, name="corridor",
                                        exchanges=False)
    rep = make_report(d, tmp_path / "out", snapshots=[0, 10, 999])
    _same_metrics(rep, metrics)
    _same_metrics(rep, hand_summary(steps, 8))
    assert rep["exchanges"] == 0
    assert rep["out_dir"] == str(tmp_path / "out")
    assert Path(rep["pictures"]["exchanges"]).stat().st_size > 5000
    assert Path(rep["pictures"]["snapshots"]).stat().st_size > 5000


def test_torn_record_reports_up_to_the_tear(run, tmp_path):
    d, path, _, head, _, steps = run
    data = path.read_bytes()
    rnd = random.Random(7)
    # Two anywhere, one late enough that time to goal (tick 238 of 250) is in the prefix.
    cuts = [rnd.randrange(head + 1, len(data) - 1) for _ in range(2)] + [int(len(data) * 0.98)]
    reached = False
    for cut in cuts:
        torn = tmp_path / f"torn-{cut}"
        torn.mkdir()
        (torn / "record.dmr").write_bytes(data[:cut])
        rec = record.read(torn)
        rep = make_report(torn)
        k = len(rec.ticks)
        assert 0 < k < len(steps), "the cut should fall inside the tick frames"
        assert [int(t["tick"]) for t in rec.ticks] == [s[0] for s in steps[:k]]
        _same_metrics(rep, engine_metrics(steps[:k], rec.n))
        _same_metrics(rep, hand_summary(steps[:k], rec.n))
        reached |= rep["time_to_goal"] is not None
        assert rep["tick_frames"] == k
        assert rep["torn"] == rec.torn
        assert rep["ended"] is False
        assert "torn" in (torn / "report" / "report.md").read_text() or not rec.torn
        for p in rep["pictures"].values():
            assert Path(p).stat().st_size > 5000
    assert reached, "no cut reached the time to goal: move the late cut"


def test_header_only_record(run, tmp_path):
    _, path, _, head, _, _ = run
    d = tmp_path / "empty"
    d.mkdir()
    (d / "record.dmr").write_bytes(path.read_bytes()[:head] + b"\x05\x00")
    rep = make_report(d)
    assert rep["tick_frames"] == 0 and rep["ticks"] == 0 and rep["torn"] is True
    _same_metrics(rep, hand_summary([], 12))
    assert "survivors" not in rep["pictures"]
    assert all(Path(p).is_file() for p in rep["pictures"].values())


def test_missing_or_broken_record_is_a_report_error(run, tmp_path):
    with pytest.raises(ReportError, match="no run record"):
        make_report(tmp_path)
    _, path, _, head, _, _ = run
    (tmp_path / "record.dmr").write_bytes(path.read_bytes()[: head // 2])
    with pytest.raises(ReportError):
        make_report(tmp_path)


def test_cli(run, tmp_path, capsys):
    from daedalus.cli import report as cli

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
