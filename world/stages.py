"""Scenario rules applied by the world, never by a learner (SPEC §5, thesis §6.4.1).

Field: one stage; the run ends after ``steps`` steps.

Corridor: every active robot heads for the goal of the current stage. A robot has
*reached* the goal once it has been within the goal radius at any tick of the stage
(``engine.ever_at_goal``): Fig 7.2 counts "the robots that survived to reach the goal at
each stage", and the ones that do not go on are those "left behind (due to obstacle
cul-de-sacs)" (thesis §6.4.1, §7.4), not the ones the crowd arriving behind them pushed
back out of a 4R disc. The stage closes when every active robot has reached it, or when
``steps`` steps have passed since it opened. Then the robots that reached it go on to
the next stage and are repaired (``damaged`` cleared); the others are left behind:
inactive, stopped, still bodies that others can sense. The run ends after the last
stage or when nobody is left.

Field: reachability stays Chapter 5's, the robots within the goal radius "at the end of
the permitted time interval" (thesis §4.4); ``reachability_ever`` is reported beside it.
"""

from __future__ import annotations

import numpy as np


def apply(engine) -> list[tuple[int, int, int, int]]:
    """Close stages that are due; returns ``(env, stage, survivors, damaged_survivors)``."""
    sc = engine.sc
    closed = []
    last = sc.world_stages - 1
    field = sc.world_kind == "field"
    if field and engine.stage_tick.max() < sc.world_steps:
        return closed  # the common step: no field is due
    timeout_any = (engine.stage_tick >= sc.world_steps) & ~engine.done
    if field:
        due = timeout_any
    else:
        act = engine.active
        all_in = (act.any(axis=1)) & ~(act & ~engine.ever_at_goal).any(axis=1)
        due = timeout_any | (all_in & ~engine.done)
    if not due.any():
        return closed
    for e in np.nonzero(due)[0]:
        act = engine.active[e]
        reached = engine.at_goal[e] if sc.world_kind == "field" else engine.ever_at_goal[e]
        arrived = act & reached
        timeout = engine.stage_tick[e] >= sc.world_steps
        if sc.world_kind == "field":
            if timeout:
                closed.append((int(e), 0, int(arrived.sum()),
                               int((arrived & engine.damaged[e]).sum())))
                engine.done[e] = True
            continue
        if not (timeout or (act.any() and arrived[act].all())):
            continue
        s = int(engine.stage[e][act].max()) if act.any() else last
        closed.append((int(e), s, int(arrived.sum()), int((arrived & engine.damaged[e]).sum())))
        engine.active[e] = arrived
        engine.vel[e][~arrived] = 0.0
        engine.stage_tick[e] = 0
        if s >= last or not arrived.any():
            engine.done[e] = True
        else:
            engine.stage[e][arrived] = s + 1
            engine.damaged[e][arrived] = False
            engine.at_goal[e][arrived] = False
    return closed
