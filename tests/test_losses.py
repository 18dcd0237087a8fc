"""Where robots are lost: each robot a stage leaves behind gets the first class that fits."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from observer.experiments.losses import CLASSES, WINDOW, LossTracker, summary


def _engine(pos):
    n = len(pos)
    sc = SimpleNamespace(goal_radius=200.0, sensor_range=75.0, obstacle_margin=20.0, R=50.0,
                         world_width=1600.0)
    return SimpleNamespace(
        sc=sc, pos=np.array([pos], float), active=np.ones((1, n), bool), tick=0,
        goals=np.array([[[1000.0, 500.0]]]), obstacles=np.array([[[300.0, 100.0]]]),
        radii=np.array([[30.0]]))


def test_each_lost_robot_gets_the_first_class_that_fits():
    start = [[900.0, 500.0],   # near the goal (within 200 + 75 of its centre)
             [100.0, 800.0],   # will move 40 toward the goal in the window: still moving
             [300.0, 170.0],   # 40 from the obstacle's edge (<= 20 + 50), with company
             [340.0, 160.0],   # its companion, also by the obstacle
             [100.0, 450.0],   # alone, no obstacle near: cut off
             [600.0, 900.0], [640.0, 900.0],  # a still pair in the open: other
             [990.0, 500.0]]   # reached the goal: goes on, not lost
    eng = _engine(start)
    tr = LossTracker(eng, stages=1)
    for _ in range(WINDOW + 5):
        tr.before()
        eng.pos[0, 1, 0] += 40.0 / WINDOW  # robot 1 toward the goal (+x)
        eng.tick += 1
    eng.active[0, :7] = False  # the stage closes: all but robot 7 are left behind
    tr.after(SimpleNamespace(closed=[(0, 0, 1, 0)]))
    got = tr.counts[0, 0].tolist()
    assert dict(zip(CLASSES, got)) == {"near goal": 1, "still moving": 1,
                                       "stuck at obstacle": 2, "cut off": 1, "other": 2}
    assert tr.alone[0, 0] == 3  # robots 0, 1 and 4 had nobody within 75
    assert {p[4] for p in tr.points} == {0, 1, 2, 3, 4}
    s = summary(tr.counts, tr.alone)
    assert s["total_per_run"] == 7 and s["alone_per_run"] == 3


def test_a_robot_that_goes_on_is_never_counted():
    eng = _engine([[100.0, 100.0], [120.0, 100.0]])
    tr = LossTracker(eng, stages=1)
    tr.before()
    eng.tick += 1
    tr.after(SimpleNamespace(closed=[(0, 0, 2, 0)]))  # both went on (still active)
    assert tr.counts.sum() == 0 and tr.points == []
