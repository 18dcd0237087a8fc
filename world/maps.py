"""Maps: a PNG occupancy picture (dark = wall) turned into the wall segments of a scenario.

A wall is a row ``[x1, y1, x2, y2, thickness]`` in world units: the solid wall is the
capsule of every point within ``thickness / 2`` of the segment (x1, y1)-(x2, y2).

Pixel (col, row) of an H-row picture covers x in ``[col*scale, (col+1)*scale]`` and
y in ``[(H-1-row)*scale, (H-row)*scale]``: the origin is the bottom-left corner of the
picture and y grows upwards (row 0, the top of the picture, is the top of the world).

Dark pixels are merged greedily into axis-aligned rectangles, row by row from the top:
a run of consecutive dark pixels in a row extends the rectangle of the row above that
has exactly the same columns ``[col0, col1)``, else it starts a new rectangle. A
vertical wall thus becomes one tall rectangle and a horizontal wall one wide one. Each
rectangle becomes one capsule along its longer axis, as thick as its shorter side, its
ends inset by half the thickness so the capsule covers the rectangle except for its
rounded corners (a square becomes a zero-length segment: a disc of the square's side).

A rectangle thicker than :data:`MAX_STRIP` pixels is first cut along its longer axis
into strips at most that thick: the rounded corners of a thicker capsule would leave
the centres of its corner pixels outside the wall.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
from PIL import Image, UnidentifiedImageError

from world.errors import ScenarioError

MAX_SIDE = 4096
"""The largest picture accepted, in pixels per side."""

MAX_STRIP = 3
"""The thickest capsule made, in pixels: up to 3 its corner pixel centres lie inside it."""


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _open(path, source: str) -> Image.Image:
    """The decoded PNG at ``path``, checked to be at most MAX_SIDE x MAX_SIDE pixels."""
    p = Path(path)
    if not p.exists():
        raise ScenarioError(f"{source}: map file {str(p)!r} does not exist")
    if not p.is_file():
        raise ScenarioError(f"{source}: map {str(p)!r} is not a file")
    too_large = f"larger than the limit of {MAX_SIDE} x {MAX_SIDE} pixels"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            im = Image.open(p)
    except (Image.DecompressionBombWarning, Image.DecompressionBombError):
        raise ScenarioError(f"{source}: map {str(p)!r} is {too_large}") from None
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError, EOFError) as exc:
        raise ScenarioError(f"{source}: map file {str(p)!r} is not a readable PNG "
                            f"({_one_line(exc)})") from None
    width, height = im.size
    problem = None
    if im.format != "PNG":
        problem = f"is not a PNG (it is {im.format})"
    elif width > MAX_SIDE or height > MAX_SIDE:
        problem = f"is {width} x {height} pixels, {too_large}"
    else:
        try:
            im.load()
        except (OSError, SyntaxError, ValueError, EOFError) as exc:
            problem = f"is not a readable PNG ({_one_line(exc)})"
    if problem is not None:
        im.close()
        raise ScenarioError(f"{source}: map file {str(p)!r} {problem}")
    return im


def _check_scale(scale, source: str) -> float:
    try:
        value = float(scale)
    except (TypeError, ValueError):
        value = math.nan
    if isinstance(scale, bool) or not math.isfinite(value) or value <= 0:
        raise ScenarioError(f"{source}: map scale must be a finite number > 0, got {scale!r}")
    return value


def _luminance(im: Image.Image) -> np.ndarray:
    """(H, W) float64 luminance in [0, 1] (1 = white); transparent pixels count as white."""
    if im.mode.startswith("I"):  # 16-bit greyscale: Pillow's "L" conversion would clip
        return np.clip(np.asarray(im, dtype=np.float64) / 65535.0, 0.0, 1.0)
    if "A" in im.getbands() or im.has_transparency_data:
        white = Image.new("RGBA", im.size, (255, 255, 255, 255))
        im = Image.alpha_composite(white, im.convert("RGBA"))
    return np.asarray(im.convert("L"), dtype=np.float64) / 255.0


def _rectangles(dark: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Disjoint rectangles ``(row0, row1, col0, col1)`` (half-open, pixels) covering the
    True cells of the (H, W) bool array ``dark`` exactly, merged as the module says."""
    done: list[list[int]] = []
    above: dict[tuple[int, int], list[int]] = {}  # [col0, col1) -> open rectangle
    for row in range(dark.shape[0]):
        edges = np.flatnonzero(np.diff(np.concatenate(([0], dark[row].view(np.int8), [0]))))
        here: dict[tuple[int, int], list[int]] = {}
        for col0, col1 in zip(edges[0::2].tolist(), edges[1::2].tolist()):
            rect = above.get((col0, col1))
            if rect is None:
                rect = [row, row + 1, col0, col1]
                done.append(rect)
            else:
                rect[1] = row + 1
            here[(col0, col1)] = rect
        above = here
    return [tuple(r) for r in done]


def _strips(rect: tuple[int, int, int, int]) -> list[tuple[int, int, int, int]]:
    """``rect`` cut along its longer axis into near-equal strips at most MAX_STRIP thick."""
    row0, row1, col0, col1 = rect
    rows, cols = row1 - row0, col1 - col0
    thick = min(rows, cols)
    count = -(-thick // MAX_STRIP)
    cuts = [thick * k // count for k in range(count + 1)]
    if cols >= rows:  # horizontal: strips of rows
        return [(row0 + a, row0 + b, col0, col1) for a, b in zip(cuts, cuts[1:])]
    return [(row0, row1, col0 + a, col0 + b) for a, b in zip(cuts, cuts[1:])]


def walls_from_png(path, scale: float, threshold: float = 0.5, *,
                   source: str = "<map>") -> np.ndarray:
    """(W, 5) float64 rows [x1, y1, x2, y2, thickness] in world units, one per wall.

    ``scale`` is the side of one pixel in world units; a pixel is wall when its
    luminance / 255 is below ``threshold`` (in (0, 1]). Horizontal walls run left to
    right (y1 == y2), vertical ones bottom to top (x1 == x2); a square block gives a
    zero-length segment (a disc whose diameter is the square's side). Rows are ordered
    by their rectangle's top pixel row, then its left column. A picture without a dark
    pixel gives a (0, 5) array. Raises :class:`ScenarioError`, one line naming
    ``source``, for a missing or unreadable file, a picture larger than 4096 x 4096
    pixels, a scale that is not a finite number > 0 or a threshold outside (0, 1].
    """
    s = _check_scale(scale, source)
    try:
        level = float(threshold)
    except (TypeError, ValueError):
        level = math.nan
    if isinstance(threshold, bool) or not 0.0 < level <= 1.0:
        raise ScenarioError(f"{source}: map threshold must be in (0, 1], got {threshold!r}")
    with _open(path, source) as im:
        dark = _luminance(im) < level
    height = dark.shape[0]
    pieces = [piece for rect in _rectangles(dark) for piece in _strips(rect)]
    strips = sorted(pieces, key=lambda r: (r[0], r[2]))  # top row, then left column
    walls = np.zeros((len(strips), 5), dtype=np.float64)
    for i, (row0, row1, col0, col1) in enumerate(strips):
        x0, x1 = col0 * s, col1 * s
        y0, y1 = (height - row1) * s, (height - row0) * s
        if x1 - x0 >= y1 - y0:
            t, ym = y1 - y0, (y0 + y1) / 2
            walls[i] = (x0 + t / 2, ym, x1 - t / 2, ym, t)
        else:
            t, xm = x1 - x0, (x0 + x1) / 2
            walls[i] = (xm, y0 + t / 2, xm, y1 - t / 2, t)
    return walls


def map_extent(path, scale, *, source: str = "<map>") -> tuple[float, float]:
    """(width, height) in world units of the PNG at ``path`` whose pixels are ``scale``
    world units wide, so a scenario can size its world to its map. Raises
    :class:`ScenarioError` as :func:`walls_from_png` does."""
    s = _check_scale(scale, source)
    with _open(path, source) as im:
        width, height = im.size
    return (width * s, height * s)
