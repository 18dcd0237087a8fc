"""A movie of a run from its record: ``daedalus report RUN --movie``.

Each frame draws the stage where most active robots are (``minimap.view_box``, widened
so an edge obstacle and the goal circle are whole): obstacles and walls, the stage's
goal with its reach circle, every robot coloured by its state (the dashboard's states:
inactive, active, at goal, stuck, collided, dead), a caption with the tick, the stage
and the robots at the goal, and a legend of the colours with a scale bar of R. Frames are drawn
with Pillow and written as an MP4 when an ffmpeg is importable (``imageio-ffmpeg``), else
as an animated GIF (Pillow's own writer), so a movie needs nothing beyond the
project's dependencies.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from observer.minimap import (
    STATE_NAMES,
    current_stage,
    positions_xy,
    robot_states,
    view_box,
)
from observer.view import WorldInfo, frame_from_tick, info_from_header

# RGB per robot state (minimap.STATE_NAMES order), obstacles, walls, goal, background.
STATE_RGB = ((150, 150, 150), (40, 160, 60), (90, 230, 120), (230, 190, 40),
             (220, 50, 50), (190, 60, 190))
OBSTACLE_RGB, WALL_RGB, GOAL_RGB, BG_RGB, TEXT_RGB = ((90, 90, 90), (60, 60, 60),
                                                      (30, 170, 200), (250, 250, 248),
                                                      (20, 20, 20))
CAPTION_PX = 22
LEGEND_PX = 20


class MovieError(ValueError):
    """A movie that cannot be made from this record (one line for the user)."""


def frame_ticks(n_frames: int, every: int) -> list[int]:
    """Indices of the tick frames drawn: every ``every``-th, the last one always."""
    if every < 1:
        raise MovieError("--every must be >= 1")
    idx = list(range(0, n_frames, every))
    if n_frames and idx[-1] != n_frames - 1:
        idx.append(n_frames - 1)
    return idx


def framed_box(info: WorldInfo, stage: int) -> tuple[float, float, float, float]:
    """The stage's box widened by the largest obstacle radius, the goal's reach and a
    robot, so an obstacle at the edge and the goal circle are whole in the frame."""
    x0, y0, x1, y1 = view_box(info, stage)
    radii = np.asarray(info.radii, np.float64)
    pad = max(float(radii.max()) if radii.size else 0.0, float(info.goal_radius),
              0.25 * float(info.desired)) + 0.25 * float(info.desired)
    return x0 - pad, y0 - pad, x1 + pad, y1 + pad


def _legend(d, y: int, width: int, scale: float, desired: float) -> None:
    """The robot states' colours, and a scale bar of R (the lattice's desired distance)."""
    x = 6
    for name, rgb in zip(STATE_NAMES, STATE_RGB):
        d.ellipse((x, y + 5, x + 9, y + 14), fill=rgb)
        d.text((x + 13, y + 3), name, fill=TEXT_RGB)
        x += 13 + 7 * len(name) + 14
    d.ellipse((x, y + 3, x + 13, y + 16), fill=OBSTACLE_RGB)
    d.text((x + 17, y + 3), "obstacle", fill=TEXT_RGB)
    x += 17 + 7 * 8 + 14
    d.ellipse((x, y + 3, x + 13, y + 16), outline=GOAL_RGB, width=2)
    d.text((x + 17, y + 3), "goal reach", fill=TEXT_RGB)
    x += 17 + 7 * 10 + 14
    bar = max(4, int(round(desired * scale)))
    bx = width - bar - 70
    if bx > x:  # room for it beside the legend
        d.line((bx, y + 10, bx + bar, y + 10), fill=TEXT_RGB, width=2)
        d.text((bx + bar + 6, y + 3), f"R = {desired:g}", fill=TEXT_RGB)


def draw(info: WorldInfo, frame, width: int = 640):
    """One frame as a Pillow RGB image ``width`` pixels wide (height keeps the stage's
    aspect ratio, plus the caption strip on top and the legend strip below)."""
    from PIL import Image, ImageDraw

    stage = current_stage(info, frame)
    x0, y0, x1, y1 = framed_box(info, stage)
    scale = width / max(x1 - x0, 1e-9)
    height = max(1, int(round((y1 - y0) * scale)))
    img = Image.new("RGB", (width, height + CAPTION_PX + LEGEND_PX), BG_RGB)
    d = ImageDraw.Draw(img)

    def px(x, y):
        return (x - x0) * scale, CAPTION_PX + (y1 - y) * scale

    dim = max(1, int(info.dim))
    obs = np.asarray(info.obstacles, np.float64).reshape(-1, dim)
    for (ox, oy, *_), r in zip(obs, np.asarray(info.radii, np.float64)):
        cx, cy = px(ox, oy)
        rr = max(r * scale, 1.0)
        if cx + rr >= 0 and cx - rr <= width:
            d.ellipse((cx - rr, cy - rr, cx + rr, cy + rr), fill=OBSTACLE_RGB)
    for (ax, ay, bx, by), half in zip(np.asarray(info.walls).reshape(-1, 4),
                                      [*np.asarray(info.wall_radius), *[0.0] * len(info.walls)]):
        d.line((*px(ax, ay), *px(bx, by)), fill=WALL_RGB, width=max(2, int(2 * half * scale)))
    goals = np.asarray(info.goals, np.float64).reshape(-1, dim)
    if stage < len(goals):
        gx, gy = px(goals[stage][0], goals[stage][1])
        gr = max(info.goal_radius * scale, 3.0)
        d.ellipse((gx - gr, gy - gr, gx + gr, gy + gr), outline=GOAL_RGB, width=2)
        d.line((gx - 5, gy, gx + 5, gy), fill=GOAL_RGB, width=2)
        d.line((gx, gy - 5, gx, gy + 5), fill=GOAL_RGB, width=2)
    xy, states = positions_xy(info, frame), robot_states(info, frame)
    rr = max(0.25 * info.desired * scale, 2.0)
    for code in range(len(STATE_NAMES)):  # trouble drawn last, on top
        for x, y in xy[states == code]:
            if np.isfinite(x) and np.isfinite(y):
                cx, cy = px(x, y)
                d.ellipse((cx - rr, cy - rr, cx + rr, cy + rr), fill=STATE_RGB[code])
    n = len(states)
    at_goal = int((states == 2).sum())
    d.text((6, 4), f"run {info.run}  tick {frame.tick}  stage {stage + 1} of {info.stages}  "
                   f"at goal {at_goal}/{n}", fill=TEXT_RGB)
    _legend(d, CAPTION_PX + height, width, scale, float(info.desired))
    return img


def _writer(path: Path, fps: float):
    """``(append(image), close())`` for an MP4 (imageio-ffmpeg) or a GIF."""
    if path.suffix.lower() == ".mp4":
        try:
            import imageio_ffmpeg
        except ImportError:
            raise MovieError("an .mp4 needs imageio-ffmpeg (pip install imageio-ffmpeg); "
                             "or write a .gif") from None
        gen = None

        def append(img) -> None:
            nonlocal gen
            w, h = img.size
            w, h = w - w % 2, h - h % 2  # the encoder's macro blocks are 2 pixels
            if gen is None:
                gen = imageio_ffmpeg.write_frames(str(path), (w, h), fps=fps,
                                                  macro_block_size=2)
                gen.send(None)
            gen.send(np.asarray(img.crop((0, 0, w, h))).tobytes())

        def close() -> None:
            if gen is not None:
                gen.close()
        return append, close
    frames: list = []

    def append_gif(img) -> None:
        frames.append(img.convert("P", palette=1, colors=64))

    def close_gif() -> None:
        if frames:
            frames[0].save(path, save_all=True, append_images=frames[1:],
                           duration=max(20, int(round(1000 / fps))), loop=0, optimize=False)
    return append_gif, close_gif


def default_name() -> str:
    """``movie.mp4`` when an ffmpeg is importable, else ``movie.gif``."""
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return "movie.gif"
    return "movie.mp4"


def make_movie(rec, out: Path, every: int = 10, fps: float = 10.0, width: int = 640,
               progress: Callable[[int, int], None] | None = None) -> dict:
    """Write the movie of record ``rec`` (``world.record.read``) to ``out``; returns what
    was written (path, frames, ticks drawn, size)."""
    if rec.header is None or not rec.ticks:
        raise MovieError("the record has no header or no tick frames: nothing to draw")
    if fps <= 0:
        raise MovieError("--fps must be > 0")
    if width < 64:
        raise MovieError("--width must be at least 64 pixels")
    info = info_from_header(rec.header)
    idx = frame_ticks(len(rec.ticks), every)
    append, close = _writer(out, fps)
    ever = np.zeros(rec.n, bool)
    drawn = []
    try:
        j = 0
        for i, t in enumerate(rec.ticks):
            flags = np.frombuffer(t["flags"], np.uint8)
            ever |= (flags & 32).astype(bool)
            if j >= len(idx) or i != idx[j]:
                continue
            f = frame_from_tick(t, rec.n, rec.dim, state="replay")
            f.ever_joined = ever.copy()
            append(draw(info, f, width))
            drawn.append(int(t["tick"]))
            j += 1
            if progress is not None:
                progress(j, len(idx))
    finally:
        close()
    return {"movie": str(out), "frames": len(drawn), "ticks": drawn,
            "bytes": out.stat().st_size if out.exists() else 0, "fps": fps}
