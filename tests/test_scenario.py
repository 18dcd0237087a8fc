"""Scenario files: every knob, clear one-line errors, seeded layouts with keep-out."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from world import generator, scenario
from world.scenario import ScenarioError


def write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return str(p)


def test_builtins_load():
    names = scenario.builtin_names()
    assert {"field", "corridor", "corridor-small"} <= set(names)
    c = scenario.load("corridor")
    assert (c.world_width, c.world_height, c.world_stages, c.obstacles_radius) == (1600, 950, 5, 30)
    assert c.robots_vmax == 30 and c.robots_count == 60 and c.obstacles_occlusion


@pytest.mark.parametrize("text,needle", [
    ("[robots]\ncolour = 3\n", "unknown key [robots] colour"),
    ("[robot]\ncount = 3\n", "unknown section [robot]"),
    ("[robots]\ncount = \"x\"\n", "[robots] count must be an integer"),
    ("[robots]\nsensor_range = 25.0\n", "out of range [0.1, 19.9]"),
    ("[robots]\nformation = \"round\"\n", "choose one of"),
    ("[world]\nwalls = 1\n", "must be true or false"),
    ("[world\n", "not valid TOML"),
])
def test_bad_files_name_file_key_and_range(tmp_path, text, needle):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as err:
        scenario.load(path)
    msg = str(err.value)
    assert needle in msg and path in msg and "\n" not in msg


def test_cli_rejects_a_bad_file_with_exit_code_2_and_one_line(tmp_path):
    path = write(tmp_path, "[obstacles]\nradius = -4.0\n")
    proc = subprocess.run([sys.executable, "-m", "daedalus", "batch", "--scenario", path,
                           "--runs", "1"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0 and "radius" in proc.stderr


def test_overrides_are_validated():
    sc = scenario.load("field", robots_count=7)
    assert sc.robots_count == 7
    with pytest.raises(ScenarioError, match="out of range"):
        scenario.load("field", robots_dt=9.0)


@pytest.mark.parametrize("name", ["field", "corridor"])
def test_layout_honours_keep_out_and_is_seeded(name):
    sc = scenario.load(name)
    a = generator.generate(sc, 9)
    b = generator.generate(sc, 9)
    assert np.array_equal(a.obstacles, b.obstacles) and np.array_equal(a.start, b.start)
    assert len(a.obstacles) == sc.obstacles_count * sc.world_stages
    centre = generator.start_centre(sc)
    start_r = sc.robots_start_radius * sc.R
    d = np.linalg.norm(a.obstacles[a.obstacle_stage == 0] - centre, axis=1)
    assert d.min() >= start_r + sc.obstacles_keep_out + sc.obstacles_radius
    half = sc.goal_size / 2 * np.sqrt(2)
    for k, goal in enumerate(a.goals):
        d = np.linalg.norm(a.obstacles[a.obstacle_stage == k] - goal, axis=1)
        assert d.min() >= half + sc.obstacles_keep_out + sc.obstacles_radius
        lo, hi = a.stage_low[k], a.stage_high[k]
        assert lo[0] + 0.75 * sc.world_width < goal[0] < hi[0], "goal on the right side"
    assert np.all(np.linalg.norm(a.start - centre, axis=1) <= start_r)


def test_3d_layout():
    sc = scenario.load("field", world_dimension=3)
    lay = generator.generate(sc, 1)
    assert lay.start.shape == (40, 3) and lay.obstacles.shape == (90, 3)


def test_impossible_layout_is_a_user_error():
    with pytest.raises(ScenarioError, match="cannot place"):
        generator.generate(scenario.load("field", world_width=250.0, world_height=250.0,
                                         obstacles_keep_out=500.0), 1)
