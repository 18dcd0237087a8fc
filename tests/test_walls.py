"""Walls drawn in a scenario: loading, errors, contacts, sensing, kernel == reference."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from agents import params
from world import scenario
from world.engine import BatchEngine
from world.generator import generate
from world.scenario import ScenarioError


def write(tmp_path, text, name="walls.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_rooms_has_its_walls_and_the_keys_are_listed():
    sc = scenario.load("rooms")
    assert len(sc.walls_segments) == 40 and sc.obstacles_count == 60
    lay = generate(sc, 5)
    assert lay.walls.shape == (40, 4) and np.all(lay.wall_radius == 5.0)
    out = subprocess.run([sys.executable, "-m", "daedalus", "scenarios"], capture_output=True,
                         text=True, timeout=120, env={**os.environ, "COLUMNS": "250"}).stdout
    rows = {tuple(c.strip() for c in line.split("│")[1:3]) for line in out.splitlines()}
    for key in (("walls", "segments"), ("walls", "map"), ("walls", "map_scale"),
                ("obstacles", "placed")):
        assert key in rows
    assert "[x1, y1, x2, y2, thickness]" in out  # not eaten as markup


@pytest.mark.parametrize("text,needle", [
    ("[walls]\nsegments = [[0, 0, 10, 10]]\n", "entry 0"),
    ("[walls]\nsegments = [[0, 0, 10, 10, 0.0]]\n", "thickness in [0.1, 1e4]"),
    ("[walls]\nsegments = 3\n", "must be a list"),
    ("[world]\ndimension = 3\n[walls]\nsegments = [[0, 0, 10, 10, 5]]\n", "2D only"),
    ("[walls]\nmap = \"nowhere.png\"\n", "nowhere.png"),
    ("[walls]\nsegments = [[150, 0, 150, 700, 10]]\n", "start cluster"),
    ("[walls]\nsegments = [[720, 0, 720, 700, 2000]]\n", "start cluster"),
    ("[walls]\nsegments = [[787, 0, 787, 700, 200]]\n", "goal"),
])
def test_bad_walls_are_one_line_user_errors(tmp_path, text, needle):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as err:
        generate(scenario.load(path), 1)
    msg = str(err.value)
    assert needle in msg and path in msg and "\n" not in msg


def test_cli_exits_2_with_one_line_for_a_goal_inside_walls(tmp_path):
    path = write(tmp_path, "[walls]\nsegments = [[787, 0, 787, 700, 200]]\n")
    proc = subprocess.run([sys.executable, "-m", "daedalus", "batch", "--scenario", path,
                           "--runs", "1"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0 and "goal" in proc.stderr


def test_map_is_relative_to_its_scenario_file(tmp_path):
    from PIL import Image

    img = Image.new("L", (90, 70), 255)
    for y in range(10, 60):
        img.putpixel((60, y), 0)  # one dark column: a wall at x = 600..610
    img.save(tmp_path / "map.png")
    sc = scenario.load(write(tmp_path, "[walls]\nmap = \"map.png\"\nmap_scale = 10.0\n"))
    lay = generate(sc, 1)
    assert len(lay.walls) == 1 and lay.wall_radius[0] == 5.0
    assert np.allclose(lay.walls[0], [605.0, 105.0, 605.0, 595.0])


def test_walls_in_a_dict_round_trip_and_are_absent_when_unset():
    sc = scenario.load("rooms")
    assert scenario.from_dict(sc.to_dict()).walls_segments == sc.walls_segments
    assert "walls" not in scenario.load("field").to_dict()


def _one_robot(tmp_path, walls, occlusion=False):
    text = ("[world]\nwidth = 900.0\n[robots]\ncount = 2\nstart_radius = 0.1\n"
            f"[obstacles]\ncount = 0\nocclusion = {str(occlusion).lower()}\n"
            f"[walls]\nsegments = {walls}\n")
    return scenario.load(write(tmp_path, text))


def test_a_robot_pushed_into_a_wall_collides_and_a_sensed_wall_repels(tmp_path):
    sc = _one_robot(tmp_path, "[[300, 0, 300, 700, 10]]")
    eng = BatchEngine(sc, [1], params.load("lj"), mode="reference")
    eng.pos[0] = [[280.0, 150.0], [150.0, 300.0]]
    p = eng.perception(0)
    assert p.obstacle_radius[0, 0] == 5.0  # the wall as obstacle 0 (no obstacles before it)
    assert np.allclose(p.obstacle_rel[0, 0], [20.0, 0.0])  # nearest point of its axis
    assert p.obstacle_radius[1].max() == 0.0  # 150 away: beyond 5 + 20
    eng.pos[0, 0] = [296.5, 150.0]  # within 5 + robot radius 1 of the axis
    eng.vel[0] = 0.0
    res = eng.apply(np.zeros((1, 2, 2)), np.zeros((1, 2), bool))
    assert res.inside[0, 0] and res.hit[0, 0] and not res.inside[0, 1]


def test_a_wall_blocks_sight_only_with_occlusion(tmp_path):
    for occ in (False, True):
        sc = _one_robot(tmp_path, "[[300, 100, 300, 200, 10]]", occlusion=occ)
        eng = BatchEngine(sc, [1], params.load("lj"), mode="reference")
        eng.pos[0] = [[270.0, 150.0], [330.0, 150.0]]
        p = eng.perception(0)
        assert (p.robot_id[0] >= 0).any() != occ


@pytest.mark.parametrize("over", [{}, {"noise_sensor": 0.05, "noise_actuation": 0.05,
                                       "obstacles_safety_zone": True},
                                  {"controller_law": "newtonian", "robots_count": 80}])
def test_kernel_equals_reference_in_rooms(over):
    sc = scenario.load("rooms", **over)
    rules = params.load(sc.controller_law)
    fast = BatchEngine(sc, [3, 11], rules)
    ref = BatchEngine(sc, [3, 11], rules, mode="reference")
    hits = 0
    for _ in range(60):
        a, b = fast.step(), ref.step()
        assert np.array_equal(fast.pos, ref.pos) and np.array_equal(fast.vel, ref.vel)
        for field in ("lcc", "at_goal", "inside", "hit", "dist_nbrs", "active", "stage"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), field
        hits += int(a.hit.sum())
    assert fast.walls.shape[1] == 40


@pytest.mark.parametrize("content", [b"not a png at all", b""])
def test_cli_exits_2_with_one_line_for_a_bad_map(tmp_path, content):
    (tmp_path / "floor.png").write_bytes(content)
    path = write(tmp_path, "[walls]\nmap = \"floor.png\"\nmap_scale = 10.0\n")
    proc = subprocess.run([sys.executable, "-m", "daedalus", "batch", "--scenario", path,
                           "--runs", "1"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0 and "floor.png" in proc.stderr
