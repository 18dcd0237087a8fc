"""The cul-de-sac unit experiment (issue 13, item 3): placed obstacles, the trap, the grid.

Tiny sizes only: a few seeds of a few hundred ticks, one to three cells.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from observer.experiments import culdesac
from observer.experiments.culdesac import Cell, Grid, run_cell, trap_box
from world import generator, scenario
from world.scenario import ScenarioError


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


# ---------------------------------------------------------------- [obstacles] placed
def test_placed_obstacles_join_the_layout_with_their_radii():
    sc = scenario.load("field", obstacles_count=3,
                       obstacles_placed=[[100.0, 120.0, 30.0], [400, 300, 12.5]])
    lay = generator.generate(sc, 5)
    assert lay.obstacles.shape == (5, 2) and lay.radii.tolist()[3:] == [30.0, 12.5]
    assert lay.obstacles[3:].tolist() == [[100.0, 120.0], [400.0, 300.0]]
    plain = generator.generate(scenario.load("field", obstacles_count=3), 5)
    # the random part draws the same numbers with or without placed obstacles
    assert np.array_equal(lay.obstacles[:3], plain.obstacles)
    assert np.array_equal(lay.goals, plain.goals) and np.array_equal(lay.start, plain.start)


def test_placed_defaults_to_none_and_stays_out_of_existing_dicts():
    for name in ("field", "corridor"):
        sc = scenario.load(name)
        assert sc.obstacles_placed == () and "placed" not in sc.to_dict()["obstacles"]
    sc = scenario.load("cul-de-sac")
    again = scenario.from_dict(json.loads(json.dumps(sc.to_dict())))
    assert again.obstacles_placed == sc.obstacles_placed and len(sc.obstacles_placed) == 15


def test_placed_obstacle_stage_follows_x():
    sc = scenario.load("corridor", obstacles_count=0,
                       obstacles_placed=[[100, 400, 30], [1700, 400, 30], [99999, 1, 5]])
    assert generator.generate(sc, 1).obstacle_stage.tolist() == [0, 1, 4]


@pytest.mark.parametrize("value,needle", [
    ("[[100.0, 200.0]]", "entry 0 [100.0, 200.0] must be [x, y, r]"),
    ("[[1, 2, 3], [1, 2, \"x\"]]", "entry 1"),
    ("[[1, 2, 0.0]]", "r in [0.1, 1e4]"),
    ("[[1, 2, 3, 4]]", "must be [x, y, r] in 2D"),
    ("3", "must be a list of [x, y, r] entries"),
])
def test_a_bad_placed_entry_is_one_clear_error(tmp_path, value, needle):
    path = write(tmp_path, f"[obstacles]\nplaced = {value}\n")
    with pytest.raises(ScenarioError) as err:
        scenario.load(path)
    msg = str(err.value)
    assert needle in msg and path in msg and "[obstacles] placed" in msg and "\n" not in msg


def test_3d_placed_entries_take_four_numbers():
    sc = scenario.load("field", world_dimension=3, obstacles_count=0,
                       obstacles_placed=[[1, 2, 3, 4]])
    lay = generator.generate(sc, 1)
    assert lay.obstacles.tolist() == [[1.0, 2.0, 3.0]] and lay.radii.tolist() == [4.0]
    with pytest.raises(ScenarioError, match=r"\[x, y, z, r\] in 3D"):
        scenario.load("field", world_dimension=3, obstacles_placed=[[1, 2, 3]])


# ---------------------------------------------------------------- the trap
def _segment_hits(a, b, centres, radii):
    t = np.clip(((centres - a) @ (b - a)) / ((b - a) @ (b - a)), 0.0, 1.0)
    closest = a + t[:, None] * (b - a)
    return bool((np.linalg.norm(centres - closest, axis=1) < radii).any())


def test_trap_geometry_blocks_every_straight_path_and_holds_the_start():
    sc = scenario.load("cul-de-sac")
    assert sc.robots_count == 1 and sc.world_stages == 1 and sc.obstacles_count == 0
    lo, hi = trap_box(sc)
    assert lo.tolist() == [-21.0, 169.0] and hi.tolist() == [241.0, 531.0]
    for seed in range(1, 41):
        lay = generator.generate(sc, seed)
        start, goal = lay.start[0], lay.goals[0]
        assert np.all(start > lo) and np.all(start < hi), "starts inside the trap box"
        assert goal[0] - sc.goal_radius > hi[0], "the goal region lies beyond the base"
        assert _segment_hits(start, goal, lay.obstacles, lay.radii), seed


def test_the_trap_holds_a_plain_robot():
    grid = Grid.quick(seeds=4, ticks=400)
    row = run_cell((0, Cell("particle", "neither"), grid))
    assert row["escaped"] == 0 and row["reached_goal"] == 0 and row["collided"] == 0


def test_escape_measures_on_an_open_trap(tmp_path):
    """The U turned round (open toward the goal): the plain robot leaves by the base side
    (x+), around every obstacle, and reaches the goal; a disc on the start is 'through'."""
    sc = scenario.load("cul-de-sac")
    mirrored = [[240.0 - x, y, r] for x, y, r in sc.obstacles_placed]
    text = ("[world]\nkind = \"corridor\"\nwidth = 1200.0\nheight = 700.0\nsteps = 600\n"
            "walls = true\n[robots]\ncount = 1\nstart_radius = 0.2\nvmax = 30.0\n"
            "[obstacles]\ncount = 0\nradius = 30.0\nocclusion = true\n"
            f"placed = {mirrored}\n")
    grid = Grid.quick(seeds=3, ticks=600, scenario=write(tmp_path, text, "open.toml"))
    row = run_cell((0, Cell("particle", "neither"), grid))
    assert row["escaped"] == 3 and row["around"] == 3 and row["exits"]["x+"] == 3
    assert row["reached_goal"] == 3 and row["mean_escape_tick"] > 0
    start = write(tmp_path, text.replace(f"placed = {mirrored}", "placed = [[60.0, 350.0, 30.0]]"),
                  "disc.toml")  # a disc on the start: inside it from the first tick
    row = run_cell((0, Cell("particle", "neither"), Grid.quick(seeds=2, ticks=600,
                                                                scenario=start)))
    assert row["escaped"] == 2 and row["through"] == 2 and row["through_share"] == 1.0


def test_a_trap_that_does_not_hold_the_start_is_refused(tmp_path):
    path = write(tmp_path, "[world]\nkind = \"corridor\"\n[robots]\ncount = 1\n"
                 "[obstacles]\ncount = 0\nplaced = [[500.0, 350.0, 30.0]]\n")
    with pytest.raises(ScenarioError, match="starts outside the trap box"):
        run_cell((0, Cell("particle", "neither"), Grid.quick(seeds=2, ticks=5, scenario=path)))


# ---------------------------------------------------------------- the grid
def test_grid_cells_vary_only_what_plays_a_part():
    cells = Grid().cells()
    assert len(cells) == 3 * (2 * 5 + 5 + 1)
    assert {c.escape for c in cells} == set(culdesac.ESCAPES)
    assert all(c.reading is None for c in cells if c.escape != "panic")
    assert all(c.patience is None for c in cells if c.escape == "neither")
    lc = Cell("constant", "gas", None, 20).learner()
    assert lc.gas and lc.panic_rate == 0.0 and lc.patience == 20
    lc = Cell("constant", "panic", "per-allele", 5).learner()
    assert lc.survival == "mutate" and lc.panic_rate == 0.05 and lc.mutation == "per-allele"
    assert Cell("particle", "neither").learner() is None
    with pytest.raises(ValueError, match="escapes"):
        Grid(escapes=("fly",))


def test_rows_have_their_keys_and_are_deterministic():
    grid = Grid.quick(seeds=3, ticks=150, patiences=(5,), escapes=("panic",))
    a = culdesac.run_grid(grid)
    b = culdesac.run_grid(grid)
    for r in a + b:
        r.pop("seconds")
    assert a == b and len(a) == 1
    keys = {"goal_model", "escape", "reading", "patience", "seeds", "ticks", "escaped",
            "escape_rate", "escape_se", "reached_goal", "goal_rate", "goal_se",
            "mean_escape_tick", "escape_tick_se", "around", "through", "through_share",
            "through_se", "exits", "collided", "collided_rate", "collided_se",
            "mutation_events"}
    assert keys <= set(a[0]) and a[0]["mutation_events"] > 0
    assert set(a[0]["exits"]) == {"x-", "x+", "y-", "y+"}


def test_cli_quick_json(tmp_path):
    out = tmp_path / "cd"
    art = tmp_path / "cd.json"
    proc = subprocess.run([sys.executable, "-m", "daedalus", "experiment", "culdesac", "--quick",
                           "--seeds", "3", "--ticks", "100", "--json", "--out", str(out),
                           "--artifact", str(art)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout)
    assert res["cells"] == 3 and [r["escape"] for r in res["rows"]] == ["panic", "gas", "neither"]
    assert res["grid"]["seeds"] == 3 and res["grid"]["ticks"] == 100
    assert (out / "culdesac.md").is_file() and (out / "culdesac.csv").is_file()
    assert "[3/3]" in proc.stderr and art.is_file()
    bad = subprocess.run([sys.executable, "-m", "daedalus", "experiment", "culdesac", "--quick",
                          "--escapes", "fly", "--out", str(out)], capture_output=True, text=True,
                         timeout=300)
    assert bad.returncode == 2 and "escapes" in bad.stderr and "Traceback" not in bad.stderr


def test_cli_help_spells_the_module_defaults():
    from daedalus.cli import experiment_culdesac

    src = open(experiment_culdesac.__file__, encoding="utf-8").read()
    assert ",".join(culdesac.GOAL_MODELS) in src and ",".join(culdesac.READINGS) in src
    assert ",".join(map(str, culdesac.PATIENCES)) in src and ",".join(culdesac.ESCAPES) in src
    assert ",".join(culdesac.ESCAPE_CHOICES) in src.replace('"\n                    "', "")
