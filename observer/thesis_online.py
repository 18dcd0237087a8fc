"""The thesis' Chapter 6-7 numbers (Figs 6.3-7.5, Table 7.1), as stated in its text.

The figures are curves over five goals; the text states the end points (and Fig 6.3's
start). Values are robots surviving to the goal out of 60, or % where the text says %.
Each entry: ``{goal index (1-5): value}`` plus the unit.
"""

from __future__ import annotations

ROBOTS = 60

# figure -> curve label -> (unit, {goal: value}, text)
THESIS_ONLINE = {
    "6.3": {
        "DAEDALUS (collisions)": ("% colliding of survivors", {1: 38.0, 4: 8.0},
                                  "falls from about 38% to under 8% after 4 goals"),
    },
    "6.4": {
        # the offline EA run "on this more difficult task" (§6.5.2): rules evolved on the
        # large obstacles without obstructed perception (lj-large-clear), not the
        # small-obstacle rules DAEDALUS starts from
        "offline rules": ("% surviving", {5: 78.0}, "about 78% after five goals"),
        "DAEDALUS (collisions)": ("% surviving", {5: 48.0}, "roughly 48%"),
        "DAEDALUS (survival)": ("% surviving", {5: 63.0}, "63%"),
    },
    "7.2": {
        "small/small": ("% surviving", {5: 93.3}, "93.3% survived to the last goal"),
        "large/large": ("% surviving", {5: 35.0}, "35% (21 robots)"),
        "NO DAEDALUS small/large": ("% surviving", {5: 41.6}, "41.6% (25 robots)"),
        "DAEDALUS small/large 5%": ("% surviving", {5: 61.6}, "61.6% (37 robots)"),
    },
    "7.3": {
        "homogeneous 1%": ("robots", {5: 23.0}, "at most 23 robots"),
        "homogeneous 3%": ("robots", {5: 23.0}, "at most 23 robots"),
        "homogeneous 5%": ("robots", {5: 35.0}, "about 35 robots"),
        "homogeneous 7%": ("robots", {5: 35.0}, "about 35 robots"),
        "homogeneous 9%": ("robots", {5: 23.0}, "at most 23 robots"),
    },
    "7.4": {
        "heterogeneous": ("robots", {5: 29.0}, "29 or 48% of the robots"),
    },
    "7.5": {
        "extended heterogeneous": ("robots", {5: 34.0}, "on average 34 robots"),
    },
}

# "at most" entries are upper bounds, not point values.
UPPER_BOUND = {("7.3", "homogeneous 1%"), ("7.3", "homogeneous 3%"), ("7.3", "homogeneous 9%")}

# Table 7.1: survivors per mutation-rate group (1, 3, 5, 7, 9%) at the start and goals 1-5.
TABLE_7_1 = {
    0: (12, 12, 12, 12, 12),
    1: (10, 10, 11, 12, 11),
    2: (9, 8, 11, 10, 9),
    3: (6, 7, 11, 10, 8),
    4: (6, 6, 10, 9, 8),
    5: (5, 6, 10, 9, 7),
}
