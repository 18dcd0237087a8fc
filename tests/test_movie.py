"""``daedalus report RUN --movie``: a movie of a recorded run, frame by frame."""

from __future__ import annotations

import json

import numpy as np
from PIL import Image

from daedalus.cli.main import main
from observer.movie import STATE_RGB, frame_ticks
from tests.test_report import write_run
from world.record import read


def test_a_short_movie_has_a_frame_per_drawn_tick_and_shows_the_robots(tmp_path, capsys):
    write_run(tmp_path / "r")
    rec = read(tmp_path / "r")
    path = tmp_path / "m.gif"
    assert main(["report", str(tmp_path / "r"), "--movie", str(path), "--every", "7",
                 "--fps", "5", "--width", "200", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    want = frame_ticks(len(rec.ticks), 7)
    assert out["movie"]["frames"] == len(want)
    assert out["movie"]["ticks"] == [rec.ticks[i]["tick"] for i in want]
    assert out["movie"]["ticks"][-1] == rec.ticks[-1]["tick"]  # the last tick always
    im = Image.open(path)
    assert im.n_frames == len(want) and im.size[0] == 200
    im.seek(0)
    pixels = {tuple(p) for p in np.asarray(im.convert("RGB")).reshape(-1, 3)}
    assert pixels & set(STATE_RGB), "no robot drawn in the first frame"
    assert abs(im.info["duration"] - 200) <= 20  # 5 fps


def test_movie_options_are_checked_in_one_line(tmp_path, capsys):
    write_run(tmp_path / "r")
    assert main(["report", str(tmp_path / "r"), "--movie", str(tmp_path / "m.avi")]) == 2
    assert "write a .mp4 or a .gif" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "r"), "--movie", str(tmp_path / "m.gif"),
                 "--fps", "0"]) == 2
    assert frame_ticks(5, 2) == [0, 2, 4] and frame_ticks(6, 4) == [0, 4, 5]


def test_an_mp4_through_the_ffmpeg_a_registry_package_ships(tmp_path, capsys):
    import pytest

    ffmpeg = pytest.importorskip("imageio_ffmpeg")
    write_run(tmp_path / "r")
    path = tmp_path / "m.mp4"
    assert main(["report", str(tmp_path / "r"), "--movie", str(path), "--every", "9",
                 "--fps", "8", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)["movie"]
    frames = ffmpeg.read_frames(str(path))
    meta = next(frames)
    assert sum(1 for _ in frames) == out["frames"] and meta["fps"] == 8
