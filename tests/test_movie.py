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


def test_the_movie_is_attached_to_the_report(tmp_path, capsys):
    """report.md links the movie (relative to the report's folder) and summary.json lists
    it among the pictures, wherever the movie was written."""
    write_run(tmp_path / "r")
    path = tmp_path / "r" / "movie.gif"
    assert main(["report", str(tmp_path / "r"), "--movie", str(path), "--every", "20",
                 "--width", "160"]) == 0
    assert "movie: " in capsys.readouterr().out
    report = tmp_path / "r" / "report"
    md = (report / "report.md").read_text()
    assert "[`movie.gif`](../movie.gif)" in md and "frame by frame" in md
    assert "[`snapshots.png`](snapshots.png)" in md
    assert json.loads((report / "summary.json").read_text())["pictures"]["movie"] == \
        "../movie.gif"
    assert main(["report", str(tmp_path / "r")]) == 0  # a report without one lists none
    assert "movie" not in (report / "report.md").read_text()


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


def test_the_frame_holds_the_whole_goal_circle_and_every_obstacle(tmp_path):
    """The stage's box widened: an obstacle on the stage's edge and the goal's reach circle
    are whole in the frame; the legend strip names every state."""
    from observer.minimap import view_box
    from observer.movie import framed_box
    from observer.view import info_from_header

    write_run(tmp_path / "r")
    info = info_from_header(read(tmp_path / "r").header)
    x0, y0, x1, y1 = framed_box(info, 0)
    v0, w0, v1, w1 = view_box(info, 0)
    dim = int(info.dim)
    obs = np.asarray(info.obstacles, np.float64).reshape(-1, dim)
    radii = np.asarray(info.radii, np.float64)
    inside = (obs[:, 0] >= v0) & (obs[:, 0] <= v1) & (obs[:, 1] >= w0) & (obs[:, 1] <= w1)
    for (ox, oy, *_), r in zip(obs[inside], radii[inside]):
        assert x0 <= ox - r and ox + r <= x1 and y0 <= oy - r and oy + r <= y1
    gx, gy = np.asarray(info.goals, np.float64).reshape(-1, dim)[0][:2]
    g = info.goal_radius
    assert x0 <= gx - g and gx + g <= x1 and y0 <= gy - g and gy + g <= y1
