"""The observer dashboard and its braille minimap, rendered into a recording console."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
from rich.console import Console

from observer import dashboard, minimap
from observer.minimap import BRAILLE, BrailleCanvas
from observer.view import (
    FLAG_ACTIVE,
    FLAG_AT_GOAL,
    FLAG_DAMAGED,
    FLAG_JOINED,
    Frame,
    WorldInfo,
)

W, H, STAGES, R = 1600.0, 950.0, 5, 50.0
BEST = 13  # the robot given the highest worthiness


def world(n: int = 20, m: int = 30, dim: int = 2, seed: int = 0) -> WorldInfo:
    rng = np.random.default_rng(seed)
    obstacles = rng.uniform(0, 1, (m, dim)) * np.r_[STAGES * W, H, H][:dim]
    goals = np.zeros((STAGES, dim))
    goals[:, 0] = np.arange(STAGES) * W + 0.9 * W
    goals[:, 1] = H / 2
    return WorldInfo(run="run-7", scenario="corridor", n=n, dim=dim,
                     extent=np.r_[W, H, H][:dim], stages=STAGES, obstacles=obstacles,
                     radii=np.full(m, 30.0), goals=goals, desired=R, sensor_range=5 * R,
                     goal_radius=4 * R)


def frame(n: int = 20, dim: int = 2, stage: int = 1, tick: int = 4321) -> Frame:
    """A lattice of robots in ``stage``, one in trouble of each kind."""
    i = np.arange(n)
    pos = np.zeros((n, dim))
    pos[:, 0] = stage * W + 200 + (i % 5) * R
    pos[:, 1] = 300 + (i // 5) * R
    flags = np.full(n, FLAG_ACTIVE | FLAG_JOINED, np.uint8)
    worth = 100.0 + i
    if n > BEST:
        worth[BEST] = 999.0
    stuck = np.zeros(n, bool)
    joined = np.ones(n, bool)
    if n >= 4:
        flags[1] |= FLAG_DAMAGED
        flags[2] |= FLAG_AT_GOAL
        stuck[3] = True
        joined[0], flags[0] = False, FLAG_ACTIVE  # a dead agent
    return Frame(tick=tick, state="running", rate=12.5, pos=pos, flags=flags,
                 stage=np.full(n, stage, np.int32), lcc=n - 1, worthiness=worth,
                 mutation_rate=np.full(n, 0.05), rules_version=i.astype(np.int32) % 3,
                 stuck=stuck, joined=joined, ever_joined=np.ones(n, bool),
                 invalid={"bad_signature": 7, "stale_epoch": 2}, deaths=1, rejoins=3,
                 survivors=[18, 17], exchanges=42)


def zeros_frame(n: int = 20, dim: int = 2) -> Frame:
    z = np.zeros(n)
    return Frame(tick=0, state="starting", rate=0.0, pos=np.zeros((n, dim)),
                 flags=np.zeros(n, np.uint8), stage=np.zeros(n, np.int32), lcc=0,
                 worthiness=z, mutation_rate=z, rules_version=np.zeros(n, np.int32),
                 stuck=z.astype(bool), joined=z.astype(bool), ever_joined=z.astype(bool))


def text_of(renderable, width: int = 120) -> str:
    console = Console(record=True, width=width, height=50, file=io.StringIO())
    console.print(renderable)
    return console.export_text()


def table_ids(text: str) -> list[int]:
    """Robot ids down the agent table: the first number after its border on each row."""
    return [int(m) for m in re.findall(r"│ │ (\d+) ", text)]


def has_braille(text: str) -> bool:
    return any(BRAILLE < ord(c) <= BRAILLE + 0xFF for c in text)


# --- BrailleCanvas -------------------------------------------------------------------


def test_dot_at_origin_sets_first_bit():
    cv = BrailleCanvas(3, 2)
    cv.dot(0, 0)
    assert cv.bits[0, 0] == 0x01
    assert cv.render().plain.split("\n")[0][0] == chr(BRAILLE + 0x01)


def test_dot_bits_follow_the_unicode_numbering():
    cv = BrailleCanvas(1, 1)
    for (x, y), bit in {(1, 0): 0x08, (0, 3): 0x40, (1, 3): 0x80}.items():
        cv.bits[:] = 0
        cv.dot(x, y)
        assert cv.bits[0, 0] == bit


def test_line_sets_both_end_dots():
    cv = BrailleCanvas(10, 5)
    cv.line(1, 2, 17, 13)
    for x, y in ((1, 2), (17, 13)):
        assert cv.bits[y // 4, x // 2] & minimap._BIT[y % 4, x % 2]
    assert np.count_nonzero(cv.bits) >= 5  # and the dots between


def test_out_of_range_is_ignored():
    cv = BrailleCanvas(4, 2)
    cv.dot(-1, 0)
    cv.dot(8, 0)
    cv.dot(0, 8)
    cv.dot(float("nan"), 1)
    cv.line(-100, -100, -50, -80)
    cv.circle(1e6, 1e6, 3)
    assert not cv.bits.any()
    cv.line(-100, 1, 100, 1)  # crosses the canvas: clipped, not dropped
    assert cv.bits[0].all()


def test_later_style_wins_a_cell():
    cv = BrailleCanvas(2, 1)
    cv.circle(2, 2, 1.5, "grey35")
    cv.dot(1, 1, "red")
    spans = {(s.start, s.style) for s in cv.render().spans}
    assert (0, "red") in spans


def test_zero_size_canvas_renders():
    assert BrailleCanvas(0, 0).render().plain == ""


# --- minimap ---------------------------------------------------------------------------


def test_robot_states_by_priority():
    st = minimap.robot_states(world(), frame())
    assert st[0] == minimap.DEAD
    assert st[1] == minimap.COLLIDED
    assert st[2] == minimap.AT_GOAL
    assert st[3] == minimap.STUCK
    assert st[4] == minimap.ACTIVE
    assert minimap.current_stage(world(), frame(stage=3)) == 3


@pytest.mark.parametrize("view", ["stage", "all"])
def test_minimap_size_and_styles(view):
    text = minimap.minimap(world(), frame(), 50, 12, view=view)
    lines = text.plain.split("\n")
    assert 1 <= len(lines) <= 12 and all(len(line) == 50 for line in lines)
    styles = {str(s.style) for s in text.spans}
    assert minimap.STYLE_GOAL in styles and minimap.STYLE_OBSTACLE in styles
    if view == "stage":
        assert minimap.STATE_STYLES[minimap.COLLIDED] in styles
    else:  # 8.4 times wider than tall: fewer lines, and the swarm shares a few cells
        assert len(lines) < 12
        assert minimap.STATE_STYLES[minimap.DEAD] in styles  # the worst state wins a cell


def test_links_drawn_and_capped():
    with_links = minimap.minimap(world(), frame(), 50, 12)
    assert minimap.STYLE_LINK in {str(s.style) for s in with_links.spans}
    rng = np.random.default_rng(1)
    pts = rng.uniform(0, 2000, (5000, 2))
    pairs = minimap.link_pairs(pts, 75.0)
    assert 0 < len(pairs) <= minimap.MAX_LINKS
    d = np.linalg.norm(pts[pairs[:, 0]] - pts[pairs[:, 1]], axis=1)
    assert (d <= 75.0).all()
    small = np.array([[0.0, 0.0], [60.0, 0.0], [200.0, 0.0]])
    assert sorted(map(sorted, minimap.link_pairs(small, 75.0).tolist())) == [[0, 1]]


def test_minimap_3d_projects_xy():
    text = minimap.minimap(world(dim=3), frame(dim=3), 40, 10)
    assert has_braille(text.plain)


# --- dashboard -------------------------------------------------------------------------


def test_panels_tick_and_braille():
    out = text_of(dashboard.render(world(), frame()))
    for title in ("daedalus run", "agents", "swarm", "minimap", "agent table",
                  "invalid messages"):
        assert title in out
    assert "4321" in out and "12.5 ticks/s" in out
    assert "1-7 sort · r reverse · q quit" in out and "space pause" not in out
    assert has_braille(out)
    assert "g1 18" in out and "g2 17" in out  # survivors per goal
    assert "19 (lcc)" in out


def test_agent_counts():
    out = text_of(dashboard.render(world(), frame()))
    assert re.search(r"live\s+19 / 20", out)
    assert re.search(r"dead\s+1\b", out)
    assert re.search(r"rejoined\s+3\b", out)
    assert re.search(r"collided\s+1\b", out)
    assert re.search(r"at goal\s+5\.0 %", out)  # 1 of 20 robots
    assert re.search(r"exchanges\s+42\b", out)


def test_sort_by_worthiness_descending_puts_best_first():
    out = text_of(dashboard.render(world(), frame(), sort="worthiness", descending=True))
    ids = table_ids(out)
    assert ids[0] == BEST and ids[1:4] == [19, 18, 17]
    assert table_ids(text_of(dashboard.render(world(), frame())))[:3] == [0, 1, 2]
    asc = table_ids(text_of(dashboard.render(world(), frame(), sort="id", descending=True)))
    assert asc[:2] == [19, 18]


def test_sort_order_ties_by_id_and_every_column():
    info, fr = world(), frame()
    order = dashboard.sort_order(info, fr, "stuck", descending=True)
    assert order[0] == 3 and list(order[1:4]) == [0, 1, 2]
    for col in dashboard.SORT_COLUMNS:
        assert sorted(dashboard.sort_order(info, fr, col)) == list(range(20))
    with pytest.raises(ValueError):
        dashboard.render(info, fr, sort="nope")


def test_more_line_and_max_rows():
    out = text_of(dashboard.render(world(), frame(), max_rows=5))
    assert "… 15 more" in out
    assert len(table_ids(out)) == 5
    assert "more" not in text_of(dashboard.render(world(), frame()))  # 20 rows fit


def test_invalid_counters():
    out = text_of(dashboard.render(world(), frame()))
    assert re.search(r"bad_signature\s+7", out) and re.search(r"stale_epoch\s+2", out)
    fr = frame()
    fr.invalid = {}
    assert re.search(r"invalid messages.*\n.*none", text_of(dashboard.render(world(), fr)))


def test_replay_paused_header():
    out = text_of(dashboard.render(world(), frame(), source="replay", paused=True))
    assert "replay" in out and "PAUSED" in out and "space pause · +/- speed" in out


def test_next_sort():
    assert [dashboard.next_sort(str(k), "id") for k in range(1, 8)] == list(
        dashboard.SORT_COLUMNS)
    assert dashboard.next_sort("x", "stage") == "stage"
    assert dashboard.next_sort("8", "rules") == "rules"


@pytest.mark.parametrize("make, joined", [(lambda: zeros_frame(), 0), (lambda: zeros_frame(0), 0),
                                          (lambda: frame(0), 0), (lambda: frame(3), 3)])
def test_degenerate_frames_render(make, joined):
    info = world(n=0)
    for view in ("stage", "all"):
        out = text_of(dashboard.render(info, make(), view=view, sort="worthiness"))
        assert f"agent table · {joined} joined" in out
        assert re.search(rf"live\s+{joined} / ", out)


def test_empty_world_and_short_arrays():
    info = world(m=0)
    info.goals = np.zeros((0, 2))
    info.extent = np.zeros(2)
    fr = frame()
    fr.stage = np.zeros(3, np.int32)  # shorter than N: padded, not an error
    fr.worthiness = np.full(20, np.nan)
    out = text_of(dashboard.render(info, fr, sort="worthiness"))
    assert "—" in out


@pytest.mark.parametrize("width", [120, 70, 40])
def test_hundred_robot_corridor(width):
    info, fr = world(n=100, m=90 * STAGES), frame(n=100, stage=2)
    out = text_of(dashboard.render(info, fr, sort="mutation"), width=width)
    assert "… 80 more" in out and has_braille(out)
    assert max(len(line) for line in out.splitlines()) <= width
    out = text_of(dashboard.render(info, fr, width=90, view="all"), width=width)
    assert max(len(line) for line in out.splitlines()) <= min(90, width)


def test_minimap_draws_walls():
    """A wall across the stage in view is drawn (obstacle style) where nothing else is."""
    from dataclasses import replace

    bare = replace(world(m=0), obstacles=np.zeros((0, 2)), radii=np.zeros(0))
    walled = replace(bare, walls=np.array([[W + 100.0, 50.0, W + 100.0, H - 50.0]]),
                     wall_radius=np.array([5.0]))
    plain = minimap.minimap(bare, frame(n=0), 50, 12)
    drawn = minimap.minimap(walled, frame(n=0), 50, 12)
    assert minimap.STYLE_OBSTACLE not in {str(s.style) for s in plain.spans}
    assert minimap.STYLE_OBSTACLE in {str(s.style) for s in drawn.spans}


def test_each_robot_state_has_its_own_glyph_in_the_legend():
    from observer.minimap import DOT_GLYPH, STATE_GLYPHS, STATE_NAMES, legend

    text = legend().plain
    glyphs = [g or DOT_GLYPH for g in STATE_GLYPHS]
    assert len(set(glyphs)) == len(STATE_NAMES), "two states share a glyph"
    for glyph, name in zip(glyphs, STATE_NAMES, strict=True):
        assert f"{glyph} {name}" in text


def test_a_glyph_takes_its_robots_cell_on_the_canvas():
    from observer.minimap import BrailleCanvas as Canvas

    cv = Canvas(4, 2)
    cv.dots([0, 1], [0, 0], "green")
    cv.marks([5], [5], "✕", "bold red")
    lines = cv.render().plain.split("\n")
    assert lines[0][0] != " " and lines[1][2] == "✕"
