"""Run records: a record cut at any byte reads up to the tear; appending repairs the tail."""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from world.record import MAGIC, RecordError, RecordWriter, read


def _write(path, ticks: int = 12, end: bool = True):
    w = RecordWriter(path / "record.dmr")
    w.write({"t": "header", "v": 1, "n": 3, "dim": 2})
    for t in range(1, ticks + 1):
        w.write({"t": "tick", "tick": t, "pos": np.full((3, 2), float(t)).tobytes()})
    if end:
        w.write({"t": "end", "tick": ticks, "state": "ended"})
    w.close()
    return (path / "record.dmr").read_bytes()


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 1.0))
@example(0.966796875)  # a cut exactly after the last tick's frame
def test_a_record_cut_at_any_byte_reads_up_to_the_tear(tmp_path_factory, where):
    d = tmp_path_factory.mktemp("rec")
    data = _write(d)
    cut = len(MAGIC) + int(where * (len(data) - len(MAGIC)))
    (d / "record.dmr").write_bytes(data[:cut])
    try:
        rec = read(d)
    except RecordError as exc:  # only a torn header makes a record unreadable
        assert "no header" in str(exc) and cut < len(MAGIC) + 8 + 40
        return
    ticks = [t["tick"] for t in rec.ticks]
    assert ticks == list(range(1, len(ticks) + 1))  # every tick before the tear, in order
    for t in rec.ticks:
        assert np.frombuffer(t["pos"]).tolist() == [float(t["tick"])] * 6
    whole = cut == len(data)
    assert (rec.end is not None) == whole
    if not whole:
        # a cut exactly after the last tick's frame is a clean end of frames (a world
        # killed before it wrote the end), not a tear
        last_tick_end = len(_write(tmp_path_factory.mktemp("noend"), end=False))
        assert len(rec.ticks) < 12 or rec.torn or cut == last_tick_end


def test_corrupted_byte_stops_at_the_bad_frame(tmp_path):
    data = bytearray(_write(tmp_path))
    data[len(data) // 2] ^= 0xFF
    (tmp_path / "record.dmr").write_bytes(bytes(data))
    rec = read(tmp_path)
    assert rec.torn and 0 < len(rec.ticks) < 12


def test_append_drops_a_torn_tail(tmp_path):
    data = _write(tmp_path)
    (tmp_path / "record.dmr").write_bytes(data[:-3])
    w = RecordWriter(tmp_path / "record.dmr", append=True)
    w.write({"t": "end", "tick": 99, "state": "ended"})
    w.close()
    rec = read(tmp_path)
    assert not rec.torn and rec.end["tick"] == 99 and len(rec.ticks) == 12
