"""``daedalus replay``: frames from a record, with the live dashboard's counters."""

from __future__ import annotations

from daedalus.cli.main import main
from daedalus.cli.replay import frames
from observer.metrics import from_record
from tests.test_report import write_run
from world.record import read


def test_replay_frames_follow_the_record(tmp_path):
    write_run(tmp_path / "r")
    rec = read(tmp_path / "r")
    got = list(frames(rec))
    assert [f.tick for f, _ in got] == [t["tick"] for t in rec.ticks]
    last = got[-1][0]
    m = from_record(rec)
    assert last.survivors == m.survivors
    assert last.exchanges == sum(len(t.get("exchanges", [])) for t in rec.ticks)
    assert last.lcc == rec.ticks[-1]["lcc"]
    assert [f.tick for f, _ in frames(rec, start=30)][0] == 30


def test_replay_plain_mode_and_errors(tmp_path, capsys):
    write_run(tmp_path / "r")
    assert main(["replay", str(tmp_path / "r"), "--no-dashboard", "--every", "20"]) == 0
    out = capsys.readouterr().out
    assert "tick 20 " in out and "tick 60 " in out
    assert main(["replay", str(tmp_path / "missing")]) == 2
    assert main(["replay", str(tmp_path / "r"), "--speed", "0"]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_replay_renders_the_dashboard(tmp_path):
    """The replay view through the same renderer as live (no terminal needed)."""
    import io

    from rich.console import Console

    from observer.dashboard import render
    from observer.view import info_from_header

    write_run(tmp_path / "r")
    rec = read(tmp_path / "r")
    info = info_from_header(rec.header)
    frame, _ = list(frames(rec))[-1]
    console = Console(record=True, width=140, height=50, file=io.StringIO())
    console.print(render(info, frame, source="replay", paused=True))
    text = console.export_text()
    assert "replay" in text and str(frame.tick) in text
