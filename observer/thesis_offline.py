"""The thesis' Chapter 5 numbers (Tables 5.1-5.13 and 9.1-9.4), transcribed.

Rows are robots 20, 40, 60, 80, 100; columns obstacles 20, 40, 60, 80, 100; each a mean
of 50 runs. ``None`` is the thesis' '-' (80% never reached the goal). With the safety
zone the thesis gives reachability and time to goal for every robot count in
appendix Tables 9.1-9.4 (Tables 5.9-5.12 are their 20- and 100-robot rows) and says in
the text that no robot collided; it gives no connectivity table.
"""

from __future__ import annotations

COUNTS = (20, 40, 60, 80, 100)
_ = None


def _grid(rows):
    return {(r, o): v for r, row in zip(COUNTS, rows) for o, v in zip(COUNTS, row)}


THESIS = {
    # (law, safety_zone, metric) -> {(robots, obstacles): value}
    ("newtonian", False, "collisions"): _grid([
        [0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [0, 0, 0, 2, 3], [0, 0, 3, 3, 3], [0, 2, 2, 4, 4]]),
    ("newtonian", False, "connectivity"): _grid([
        [3, 5, 10, 8, 10], [11, 17, 25, 21, 23], [60] * 5, [80] * 5, [100] * 5]),
    ("newtonian", False, "reachability"): _grid([
        [100, 100, 95, 84, 80], [100, 97, 72, 55, 52], [0] * 5, [0] * 5, [0] * 5]),
    ("newtonian", False, "time_to_goal"): _grid([
        [1160, 1260, 1290, 1530, 1920], [1680, 1790, _, _, _], [_] * 5, [_] * 5, [_] * 5]),
    ("lj", False, "collisions"): _grid([
        [0] * 5, [0] * 5, [0] * 5, [0, 0, 0, 2, 2], [0, 1, 3, 3, 4]]),
    ("lj", False, "connectivity"): _grid([
        [10, 10, 11, 11, 11], [23] * 5, [37] * 5, [52, 52, 53, 53, 53], [67, 67, 67, 68, 68]]),
    ("lj", False, "reachability"): _grid([
        [100, 100, 98, 95, 95], [100, 100, 98, 98, 98], [100, 100, 98, 98, 98],
        [100, 100, 99, 98, 98], [100, 100, 99, 98, 98]]),
    ("lj", False, "time_to_goal"): _grid([
        [470, 480, 490, 510, 520], [520, 530, 560, 560, 580], [570, 570, 600, 600, 620],
        [610, 620, 640, 650, 660], [640, 650, 670, 680, 690]]),
    ("newtonian", True, "collisions"): _grid([[0] * 5] * 5),
    ("newtonian", True, "reachability"): _grid([
        [96, 3, 1, 0, 0], [5, 0, 0, 0, 0], [0] * 5, [0] * 5, [0] * 5]),
    ("newtonian", True, "time_to_goal"): _grid([[1850, _, _, _, _]] + [[_] * 5] * 4),
    ("lj", True, "collisions"): _grid([[0] * 5] * 5),
    ("lj", True, "reachability"): _grid([
        [100, 100, 73, 60, 63], [100, 100, 85, 74, 72], [100, 99, 87, 81, 74],
        [100, 99, 90, 86, 79], [100, 99, 90, 86, 80]]),
    ("lj", True, "time_to_goal"): _grid([
        [610, 660, _, _, _], [680, 740, 940, _, _], [740, 810, 970, 1300, _],
        [780, 860, 1000, 1170, _], [820, 900, 1050, 1200, 1740]]),
}

# Table numbers: (law, safety, metric) -> the thesis table laid out the same way.
TABLES = [
    ("5.1", "newtonian", False, "collisions", "Robots that collided with obstacles, Newtonian"),
    ("5.2", "newtonian", False, "connectivity", "Minimum robots that remain connected, Newtonian"),
    ("5.3", "newtonian", False, "reachability", "% of robots reaching the goal, Newtonian"),
    ("5.4", "newtonian", False, "time_to_goal", "Steps until 80% reach the goal, Newtonian"),
    ("5.5", "lj", False, "collisions", "Robots that collided with obstacles, LJ"),
    ("5.6", "lj", False, "connectivity", "Minimum robots that remain connected, LJ"),
    ("5.7", "lj", False, "reachability", "% of robots reaching the goal, LJ"),
    ("5.8", "lj", False, "time_to_goal", "Steps until 80% reach the goal, LJ"),
    ("5.9/9.1", "newtonian", True, "reachability", "% reaching the goal, Newtonian, safety zone"),
    ("5.10/9.2", "newtonian", True, "time_to_goal",
     "Steps until 80% reach, Newtonian, safety zone"),
    ("5.11/9.3", "lj", True, "reachability", "% reaching the goal, LJ, safety zone"),
    ("5.12/9.4", "lj", True, "time_to_goal", "Steps until 80% reach, LJ, safety zone"),
    ("safety collisions", "newtonian", True, "collisions",
     "Collisions with the safety zone, Newtonian (thesis text: none)"),
    ("safety collisions", "lj", True, "collisions",
     "Collisions with the safety zone, LJ (thesis text: none)"),
]


def thesis_value(law: str, safety: bool, metric: str, robots: int, obstacles: int):
    """The thesis' value for one cell, or ``None`` ('-' or not given)."""
    return THESIS.get((law, safety, metric), {}).get((robots, obstacles))


def thesis_given(law: str, safety: bool, metric: str, robots: int, obstacles: int) -> bool:
    """Whether the thesis reports this cell at all (a '-' counts as reported)."""
    return (robots, obstacles) in THESIS.get((law, safety, metric), {})
