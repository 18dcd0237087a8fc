"""Maps: PNG occupancy pictures become capsule walls that cover every dark pixel."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from world.maps import MAX_STRIP, map_extent, walls_from_png
from world.scenario import ScenarioError


def picture(rows: list[str]) -> np.ndarray:
    """(H, W) uint8 greyscale: '#' black, anything else white."""
    return np.array([[0 if c == "#" else 255 for c in r] for r in rows], dtype=np.uint8)


def save(tmp_path, pixels, name="map.png", mode=None) -> str:
    path = tmp_path / name
    image = pixels if isinstance(pixels, Image.Image) else Image.fromarray(pixels, mode)
    image.save(path)
    return str(path)


def as_set(walls) -> set[tuple[float, ...]]:
    return {tuple(np.round(w, 9)) for w in walls}


def seg_distance(p, w) -> float:
    a, b = w[0:2], w[2:4]
    ab = b - a
    denom = float(ab @ ab)
    u = 0.0 if denom == 0 else min(1.0, max(0.0, float((p - a) @ ab) / denom))
    return float(np.linalg.norm(p - (a + u * ab)))


def rectangle(w) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of the rectangle whose capsule the wall row ``w`` is."""
    x1, y1, x2, y2, t = w
    if y1 == y2:  # horizontal (or a square's zero-length segment)
        return x1 - t / 2, x2 + t / 2, y1 - t / 2, y1 + t / 2
    return x1 - t / 2, x1 + t / 2, y1 - t / 2, y2 + t / 2


def centre(row, col, height, scale) -> np.ndarray:
    return np.array([(col + 0.5) * scale, (height - row - 0.5) * scale])


def test_horizontal_bar(tmp_path):
    path = save(tmp_path, picture(["......", ".####.", "......"]))
    walls = walls_from_png(path, 1.0)
    assert walls.shape == (1, 5) and walls.dtype == np.float64
    assert as_set(walls) == {(1.5, 1.5, 4.5, 1.5, 1.0)}


def test_vertical_bar(tmp_path):
    path = save(tmp_path, picture(["...", ".#.", ".#.", ".#.", ".#.", "..."]))
    walls = walls_from_png(path, 1.0)
    assert as_set(walls) == {(1.5, 1.5, 1.5, 4.5, 1.0)}  # bottom to top


def test_single_pixel_is_a_disc(tmp_path):
    walls = walls_from_png(save(tmp_path, picture(["...", ".#.", "..."])), 2.0)
    assert as_set(walls) == {(3.0, 3.0, 3.0, 3.0, 2.0)}


def test_l_shape_is_two_rectangles(tmp_path):
    path = save(tmp_path, picture(["#.....", "#.....", "#.....", "######"]))
    walls = walls_from_png(path, 1.0)
    assert as_set(walls) == {(0.5, 1.5, 0.5, 3.5, 1.0), (0.5, 0.5, 5.5, 0.5, 1.0)}
    assert walls[0, 3] == 3.5  # ordered by top row: the upright first


def test_hollow_room_is_four_walls(tmp_path):
    rows = ["#####", "#...#", "#...#", "#...#", "#####"]
    walls = walls_from_png(save(tmp_path, picture(rows)), 10.0)
    assert as_set(walls) == {
        (5.0, 45.0, 45.0, 45.0, 10.0),  # top
        (5.0, 15.0, 5.0, 35.0, 10.0),  # left
        (45.0, 15.0, 45.0, 35.0, 10.0),  # right
        (5.0, 5.0, 45.0, 5.0, 10.0),  # bottom
    }
    assert walls[:, 0].tolist() == [5.0, 5.0, 45.0, 5.0]  # top, left, right, bottom
    assert walls[:, 1].tolist() == [45.0, 15.0, 15.0, 5.0]


def test_y_grows_upwards(tmp_path):
    rows = ["#...", "....", "....", "...."]
    (w,) = walls_from_png(save(tmp_path, picture(rows)), 3.0)
    assert w.tolist() == [1.5, 10.5, 1.5, 10.5, 3.0]  # near y = H * scale = 12
    rows = ["....", "....", "....", "...#"]
    (w,) = walls_from_png(save(tmp_path, picture(rows)), 3.0)
    assert w.tolist() == [10.5, 1.5, 10.5, 1.5, 3.0]


def test_scale_multiplies_everything(tmp_path):
    path = save(tmp_path, picture(["....", "###.", "....", ".#.."]))
    one, two = walls_from_png(path, 1.0), walls_from_png(path, 2.5)
    np.testing.assert_allclose(two, one * 2.5)
    assert map_extent(path, 2.5) == (10.0, 10.0)
    assert map_extent(save(tmp_path, picture(["...", "..."]), "r.png"), 0.5) == (1.5, 1.0)


def test_threshold(tmp_path):
    path = save(tmp_path, np.array([[0, 100, 200, 255]], dtype=np.uint8))
    def count(th):
        return sum(w[2] - w[0] + w[4] for w in walls_from_png(path, 1.0, th))
    assert count(0.5) == 2  # 0 and 100 (100/255 = 0.39)
    assert count(0.3) == 1
    assert count(0.8) == 3
    assert count(1.0) == 3  # 255 is never below 1
    assert walls_from_png(path, 1.0, 1e-9).shape == (1, 5)


def test_blank_picture_has_no_walls(tmp_path):
    walls = walls_from_png(save(tmp_path, picture(["....", "...."])), 1.0)
    assert walls.shape == (0, 5) and walls.dtype == np.float64


def test_colour_and_alpha(tmp_path):
    rgba = np.zeros((1, 4, 4), dtype=np.uint8)  # all black
    rgba[0, :, 3] = [255, 0, 255, 100]  # opaque, transparent, opaque, faint
    rgba[0, 2, :3] = [255, 255, 255]  # opaque white
    walls = walls_from_png(save(tmp_path, rgba, mode="RGBA"), 1.0)
    assert as_set(walls) == {(0.5, 0.5, 0.5, 0.5, 1.0)}  # faint black on white: 155, free
    walls = walls_from_png(save(tmp_path, rgba, mode="RGBA"), 1.0, 0.7)
    assert as_set(walls) == {(0.5, 0.5, 0.5, 0.5, 1.0), (3.5, 0.5, 3.5, 0.5, 1.0)}
    la = Image.fromarray(rgba[:, :, [0, 3]], "LA")
    assert walls_from_png(save(tmp_path, la, "la.png"), 1.0).shape == (1, 5)
    pal = Image.new("P", (3, 1))
    pal.putpalette([0, 0, 0, 255, 255, 255, 0, 0, 0])
    for col, index in enumerate([2, 0, 1]):  # opaque black, transparent black, white
        pal.putpixel((col, 0), index)
    path = tmp_path / "p.png"
    pal.save(path, transparency=0)
    assert as_set(walls_from_png(path, 1.0)) == {(0.5, 0.5, 0.5, 0.5, 1.0)}
    red = np.zeros((1, 2, 3), dtype=np.uint8)
    red[0, 0] = [255, 0, 0]  # luminance 76
    red[0, 1] = [0, 255, 0]  # luminance 150
    walls = walls_from_png(save(tmp_path, red, "rgb.png", "RGB"), 1.0)
    assert as_set(walls) == {(0.5, 0.5, 0.5, 0.5, 1.0)}


def test_sixteen_bit_grey(tmp_path):
    grey = np.array([[0, 30000, 40000, 65535]], dtype=np.uint16)
    walls = walls_from_png(save(tmp_path, grey), 1.0)
    assert as_set(walls) == {(0.5, 0.5, 1.5, 0.5, 1.0)}


def test_thick_block_is_cut_into_strips(tmp_path):
    rows = ["#" * 8] * 7
    walls = walls_from_png(save(tmp_path, picture(rows)), 1.0)
    assert len(walls) == 3 and (walls[:, 4] <= MAX_STRIP).all()
    assert sorted(walls[:, 4].tolist()) == [2.0, 2.0, 3.0]
    assert (walls[:, 1] == walls[:, 3]).all()  # along the longer (x) axis


def expect_error(call, source="maps-test"):
    with pytest.raises(ScenarioError) as info:
        call(source)
    message = str(info.value)
    assert source in message and "\n" not in message
    return message


def test_errors_name_the_source(tmp_path):
    good = save(tmp_path, picture(["#."]))
    assert "does not exist" in expect_error(
        lambda s: walls_from_png(tmp_path / "nope.png", 1.0, source=s))
    assert "not a file" in expect_error(lambda s: walls_from_png(tmp_path, 1.0, source=s))
    text = tmp_path / "notes.png"
    text.write_text("not a picture\nat all\n")
    assert "not a readable PNG" in expect_error(lambda s: walls_from_png(text, 1.0, source=s))
    jpeg = tmp_path / "photo.png"
    Image.new("L", (2, 2)).save(jpeg, format="JPEG")
    assert "not a PNG" in expect_error(lambda s: walls_from_png(jpeg, 1.0, source=s))
    raw = open(save(tmp_path, picture(["#.#", ".#.", "#.#"] * 5), "big.png"), "rb").read()
    cut = tmp_path / "cut.png"
    cut.write_bytes(raw[: len(raw) - 30])  # IEND and part of the pixel data gone
    assert "not a readable PNG" in expect_error(lambda s: walls_from_png(cut, 1.0, source=s))
    for scale in (0, -1.0, math.nan, math.inf, "big", None, True):
        assert "scale" in expect_error(lambda s, x=scale: walls_from_png(good, x, source=s))
        assert "scale" in expect_error(lambda s, x=scale: map_extent(good, x, source=s))
    for threshold in (0, -0.1, 1.0001, math.nan, "half"):
        assert "threshold" in expect_error(
            lambda s, x=threshold: walls_from_png(good, 1.0, x, source=s))
    assert expect_error(lambda s: walls_from_png(tmp_path / "x.png", 1.0), "<map>")
    assert expect_error(lambda s: map_extent(tmp_path / "x.png", 1.0), "<map>")


@pytest.mark.parametrize("size", [(4097, 1), (1, 4097), (5000, 5000)])
def test_too_large(tmp_path, size):
    path = save(tmp_path, Image.new("L", size, 255))
    assert "4096 x 4096" in expect_error(lambda s: walls_from_png(path, 1.0, source=s))
    assert "4096 x 4096" in expect_error(lambda s: map_extent(path, 1.0, source=s))


def test_largest_allowed(tmp_path):
    path = save(tmp_path, Image.new("L", (4096, 2), 0))
    assert map_extent(path, 1.0) == (4096.0, 2.0)
    walls = walls_from_png(path, 1.0)
    assert as_set(walls) == {(1.0, 1.0, 4095.0, 1.0, 2.0)}


FIXTURE = [HealthCheck.function_scoped_fixture]  # tmp_path is only a scratch directory
binary = st.integers(1, 12).flatmap(lambda h: st.integers(1, 12).flatmap(
    lambda w: st.lists(st.lists(st.booleans(), min_size=w, max_size=w),
                       min_size=h, max_size=h)))


@settings(max_examples=300, deadline=None, suppress_health_check=FIXTURE)
@given(cells=binary, scale=st.sampled_from([0.25, 1.0, 3.0, 7.5]))
def test_walls_cover_dark_pixels_and_only_them(tmp_path, cells, scale):
    dark = np.array(cells, dtype=bool)
    height, width = dark.shape
    path = save(tmp_path, np.where(dark, 0, 255).astype(np.uint8))
    walls = walls_from_png(path, scale)
    assert walls.shape[1] == 5 and (walls[:, 4] > 0).all()
    assert (walls[:, 4] <= MAX_STRIP * scale + 1e-9).all()
    for row, col in zip(*np.nonzero(dark)):
        p = centre(row, col, height, scale)
        assert any(seg_distance(p, w) <= w[4] / 2 + 1e-9 for w in walls), (row, col)
    covered = np.zeros_like(dark, dtype=int)
    for w in walls:
        mid = (w[0:2] + w[2:4]) / 2
        col, row = int(mid[0] // scale), height - 1 - int(mid[1] // scale)
        assert dark[row, col], "a segment midpoint lies in a white pixel"
        x0, x1, y0, y1 = (round(v / scale) for v in rectangle(w))
        assert 0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height
        block = (slice(height - y1, height - y0), slice(x0, x1))
        assert dark[block].all(), "a rectangle covers a white pixel"
        covered[block] += 1
    assert (covered == dark).all()  # the rectangles tile the dark pixels exactly
    assert walls_from_png(path, scale).tolist() == walls.tolist()  # deterministic


@settings(max_examples=150, deadline=None, suppress_health_check=FIXTURE)
@given(data=st.data())
def test_damaged_files_give_only_scenario_errors(tmp_path, data):
    rows = ["##..#", "#....", "..###"]
    raw = bytearray(open(save(tmp_path, picture(rows), "good.png"), "rb").read())
    if data.draw(st.booleans()):
        raw = raw[: data.draw(st.integers(1, len(raw) - 1))]
    for _ in range(data.draw(st.integers(0, 4))):
        raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
    path = tmp_path / "bad.png"
    path.write_bytes(bytes(raw))
    try:
        walls = walls_from_png(path, 1.0, source="bad-map")
    except ScenarioError as exc:
        assert "bad-map" in str(exc) and "\n" not in str(exc)
    else:
        assert walls.ndim == 2 and walls.shape[1] == 5
