"""Benchmark of the batch engine against the reference mind step, side by side.

- training world (offline field, 40 robots, 90 obstacles, LJ, 2000 steps): compiled
  kernel on one thread, and in the same run the reference path (``world.perceive`` +
  ``agents.mind.mind_step`` + ``world.body``, plain numpy) over the same environments
  and the same first steps; the ratio compares the two on that common window;
- rooms world (60 robots, 40 walls, 60 obstacles, obstructed perception, LJ): the
  kernel on the same environments and steps, as robot-steps/s beside the field's
  (``rooms_vs_field``; each rooms repeat runs right before a field repeat); and the
  same world with the field's 40 robots (``rooms40_vs_field``): a robot's cost grows
  with the swarm it senses, so this row separates the walls' cost from the swarm's;
  then, each beside a field run, the rooms without line-of-sight certificates (the
  same trajectories: what they save), without occlusion, walls or obstacles; and the
  rooms beside a field with occlusion on and the rooms' 60 robots (``field_occluded``:
  what the walls and rooms cost over the same perception and swarm);
- scale: 1,000, 3,000 and 10,000 robots with 100 obstacles, robots on a jittered
  hexagonal lattice at spacing R in a world sized for them (constant density), one
  thread; beside each repeat the same window on every thread through the wide step
  (``world.kernel.wide``: one environment's robots over the threads), with the final
  positions checked equal.

Both sides are timed the same way: best (minimum wall time) of ``repeats`` runs, each
on a fresh engine (environments reset, the scale lattice re-placed), so no repeat
times an environment that has already finished. Every timed window reports that its
work was live: the steps every environment actually advanced (``live_steps``, from
the engine's own stage clock, which stops when an environment is done), the mean
displacement of a robot over the window and over its last step.
"""

from __future__ import annotations

import time

import numpy as np

from daedalus.bench.lattices import lattice, scale_world

TIMING = "best of {repeats} (minimum wall time), a fresh engine each repeat"


def _engine(sc, envs, rules, mode="kernel"):
    from world.engine import BatchEngine

    return BatchEngine(sc, list(range(1, envs + 1)), rules, mode=mode)


def _timed_steps(eng, steps: int) -> float:
    t0 = time.perf_counter()
    for _ in range(steps):
        eng.step()
    return time.perf_counter() - t0


def _live_window(eng, steps: int) -> tuple[float, dict]:
    """Time ``steps`` steps of ``eng``; the seconds and the evidence the work was live."""
    start = eng.pos.copy()
    ticks0 = eng.stage_tick.copy()
    t = _timed_steps(eng, steps - 1) if steps > 1 else 0.0
    before = eng.pos.copy()
    t += _timed_steps(eng, 1)
    live = int((eng.stage_tick - ticks0).min())  # stage_tick stops when an env is done
    check = {
        "seconds": t,
        "live_steps": live,
        "mean_displacement": float(np.linalg.norm(eng.pos - start, axis=-1).mean()),
        "last_step_displacement": float(np.linalg.norm(eng.pos - before, axis=-1).mean()),
    }
    check["live"] = bool(live == steps and check["last_step_displacement"] > 0.0)
    return t, check


def _fmt_live(c: dict) -> str:
    return (f"live {c['live_steps']} steps, mean displacement {c['mean_displacement']:.2f} "
            f"(last step {c['last_step_displacement']:.3f})")


class _Setup:
    """What every part of :func:`bench_engine` times on: the training field (``sc``), the
    rooms world, the rules, and how (envs, steps, repeats, report)."""

    def __init__(self, envs, steps, ref_steps, repeats, report):
        from agents import params
        from world import scenario

        self.envs, self.steps, self.ref_steps = envs, steps, ref_steps
        self.repeats, self.report = repeats, report
        # world_steps = steps: the field ends exactly after the last timed step (live_steps
        # shows every environment advanced through the whole window).
        self.sc = scenario.load("field", robots_count=40, obstacles_count=90,
                                controller_law="lj", world_steps=steps)
        self.rules = params.load("lj")
        self.n = self.sc.robots_count
        self.rooms = scenario.load("rooms", world_steps=steps)

    def rate(self, robots: int, seconds: float, steps: int | None = None) -> float:
        return self.envs * robots * (self.steps if steps is None else steps) / seconds


def bench_engine(envs: int = 20, steps: int = 2000, ref_steps: int = 100,
                 scale=(1000, 3000, 10000), scale_steps: int = 50, threads: int = 1,
                 repeats: int = 3, report=print, busy_window: float = 2.0) -> dict:
    """The compiled kernel on the training field against the reference mind step on the
    same window, the rooms world (and where its time goes), the field with occlusion,
    large lattices, and (``busy_window`` > 0: seconds per window) the engine's own
    choice of step against the one-thread fused step, quiet and beside a busy core
    (daedalus.bench.engine_busy); the JSON object of ``daedalus bench engine --json``."""
    import numba

    numba.set_num_threads(threads)
    s = _Setup(envs, steps, min(ref_steps, steps), repeats, report)
    _engine(s.sc, 1, s.rules).step()  # compile (cached on disk after the first run)
    _engine(s.rooms, 1, s.rules).step()  # the walled path too
    timing = TIMING.format(repeats=repeats)
    report(f"timing: {timing}")
    out = {"timing": timing, "threads": threads, "robots": s.n,
           "obstacles": s.sc.obstacles_count, "steps": steps, "envs": envs,
           "repeats": repeats}
    out.update(_kernel_and_rooms(s))
    out["all_threads"] = _all_threads(s, threads)
    out["rooms_variants"] = _rooms_variants(s)
    out["field_occluded"] = _field_occluded(s)
    out.update(_reference(s, out["window_robot_steps_per_s"]))
    out["scale"] = _scale_rows(s, scale, scale_steps, out["robot_steps_per_s"])
    if busy_window > 0:
        from daedalus.bench.engine_busy import busy_rows

        out["beside_load"] = busy_rows(s, out["scale"],
                                       out["robot_steps_per_s"] / (s.envs * s.n), report,
                                       busy_window)
    out["live"] = bool(all(k["live"] for k in out["kernel_repeats"])
                       and all(c["live"] for c in out["reference_repeats"])
                       and all(r["live"] for r in out["scale"]) and out["rooms"]["live"]
                       and out["rooms40"]["live"] and out["all_threads"]["live"]
                       and all(v["live"] for v in out["rooms_variants"]))
    report(f"every timed window live: {out['live']}")
    return out


def _kernel_and_rooms(s: _Setup) -> dict:
    """The kernel on the field (the first ref_steps, the window the reference is compared
    on, then the rest) and on the rooms, with 60 and with 40 robots, repeat by repeat."""
    n, envs, steps, report = s.n, s.envs, s.steps, s.report
    rooms40 = s.rooms.with_overrides(robots_count=n)
    kernel_rep, rooms_rep, rooms40_rep = [], [], []
    for r in range(s.repeats):
        for world, reps, label in ((s.rooms, rooms_rep, "rooms"),
                                   (rooms40, rooms40_rep, f"rooms {n} robots")):
            _, c = _live_window(_engine(world, envs, s.rules), steps)
            reps.append(c)
            report(f"{label} repeat {r + 1}: {c['seconds']:.3f} s; {_fmt_live(c)}")
        eng = _engine(s.sc, envs, s.rules)
        tw, cw = _live_window(eng, s.ref_steps)
        rest, cr = (_live_window(eng, steps - s.ref_steps) if steps > s.ref_steps
                    else (0.0, None))
        full = {"seconds": tw + rest, "window": cw, "rest": cr,
                "live": bool(cw["live"] and (cr is None or cr["live"]))}
        kernel_rep.append(full)
        report(f"kernel repeat {r + 1}: {full['seconds']:.3f} s; window {_fmt_live(cw)}"
               + (f"; rest {_fmt_live(cr)}" if cr else ""))
    t_full = min(k["seconds"] for k in kernel_rep)
    full_rate = s.rate(n, t_full)
    window_rate = s.rate(n, min(k["window"]["seconds"] for k in kernel_rep), s.ref_steps)
    report(f"kernel: {envs} envs x {n} robots x {steps} steps in {t_full:.2f} s (best of "
           f"{s.repeats}) = {full_rate / 1e6:.2f} M robot-steps/s")
    t_rooms = min(c["seconds"] for c in rooms_rep)
    rooms, rooms_rate = s.rooms, s.rate(s.rooms.robots_count, t_rooms)
    report(f"rooms: {envs} envs x {rooms.robots_count} robots x {steps} steps, "
           f"{len(rooms.walls_segments)} walls, {rooms.obstacles_count} obstacles in "
           f"{t_rooms:.2f} s = {rooms_rate / 1e6:.2f} M robot-steps/s, "
           f"{rooms_rate / full_rate:.2f}x the field's")
    rooms40_rate = s.rate(n, min(c["seconds"] for c in rooms40_rep))
    report(f"rooms with {n} robots: {rooms40_rate / 1e6:.2f} M robot-steps/s, "
           f"{rooms40_rate / full_rate:.2f}x the field's")
    return {
        "robot_steps_per_s": full_rate, "window_steps": s.ref_steps,
        "window_robot_steps_per_s": window_rate, "kernel_repeats": kernel_rep,
        "rooms": {"robots": rooms.robots_count, "walls": len(rooms.walls_segments),
                  "obstacles": rooms.obstacles_count, "occlusion": rooms.obstacles_occlusion,
                  "robot_steps_per_s": rooms_rate, "repeats": rooms_rep,
                  "live": all(c["live"] for c in rooms_rep)},
        "rooms_vs_field": rooms_rate / full_rate,
        "rooms40": {"robots": n, "robot_steps_per_s": rooms40_rate, "repeats": rooms40_rep,
                    "live": all(c["live"] for c in rooms40_rep)},
        "rooms40_vs_field": rooms40_rate / full_rate,
    }


def _all_threads(s: _Setup, threads: int) -> dict:
    """The training field on every numba thread (environments in parallel), each repeat
    beside a run on ``threads`` threads."""
    import numba

    every = numba.config.NUMBA_NUM_THREADS
    many, one = [], []
    try:
        for _ in range(s.repeats):
            numba.set_num_threads(threads)
            one.append(_live_window(_engine(s.sc, s.envs, s.rules), s.steps)[0])
            numba.set_num_threads(every)
            many.append(_live_window(_engine(s.sc, s.envs, s.rules), s.steps)[1])
    finally:
        numba.set_num_threads(threads)
    rate = s.rate(s.n, min(c["seconds"] for c in many))
    beside = s.rate(s.n, min(one))
    s.report(f"kernel on {every} threads: {rate / 1e6:.2f} M robot-steps/s, "
             f"{rate / beside:.2f}x {threads} thread(s) beside it")
    return {"threads": every, "robot_steps_per_s": rate, "beside_robot_steps_per_s": beside,
            "vs_beside": rate / beside, "repeats": many,
            "live": all(c["live"] for c in many)}


def _rooms_variants(s: _Setup) -> list[dict]:
    """Where the rooms' time goes: the same world without one of its parts each, beside a
    field run each repeat (the first: without line-of-sight certificates,
    world.kernel.sight: the same trajectories bit for bit, so it measures what the
    certificates save)."""
    variants = []
    for label, over in (("no sight certificates", None),
                        ("no occlusion", {"obstacles_occlusion": False}),
                        ("no walls", {"walls_segments": ()}),
                        ("no obstacles", {"obstacles_count": 0}),
                        ("no walls, no obstacles", {"walls_segments": (),
                                                    "obstacles_count": 0})):
        world = s.rooms.with_overrides(**over) if over is not None else s.rooms
        reps, field_s = [], []
        for _ in range(s.repeats):  # beside a field run each, as the machine drifts
            field_s.append(_live_window(_engine(s.sc, s.envs, s.rules), s.steps)[0])
            eng = _engine(world, s.envs, s.rules)
            if over is None:
                eng.disable_sight_certificates()
            reps.append(_live_window(eng, s.steps)[1])
        rate = s.rate(world.robots_count, min(c["seconds"] for c in reps))
        beside = s.rate(s.n, min(field_s))
        variants.append({"label": label, "robot_steps_per_s": rate,
                         "field_robot_steps_per_s": beside, "vs_field": rate / beside,
                         "repeats": reps, "live": all(c["live"] for c in reps)})
        s.report(f"rooms, {label}: {rate / 1e6:.2f} M robot-steps/s, {rate / beside:.2f}x "
                 f"the field's beside it ({beside / 1e6:.2f} M)")
    return variants


def _field_occluded(s: _Setup) -> dict:
    """The rooms against a field that also tests lines of sight (occlusion on), the same
    60 robots, each repeat beside the other: the walls' and the rooms' cost alone."""
    field_occ = s.sc.with_overrides(obstacles_occlusion=True, robots_count=s.rooms.robots_count)
    occ_s, rooms_s = [], []
    for _ in range(s.repeats):
        occ_s.append(_live_window(_engine(field_occ, s.envs, s.rules), s.steps)[1])
        rooms_s.append(_live_window(_engine(s.rooms, s.envs, s.rules), s.steps)[0])
    occ_rate = s.rate(field_occ.robots_count, min(c["seconds"] for c in occ_s))
    rooms_beside = s.rate(s.rooms.robots_count, min(rooms_s))
    s.report(f"field with occlusion and {field_occ.robots_count} robots: "
             f"{occ_rate / 1e6:.2f} M robot-steps/s; the rooms beside it "
             f"{rooms_beside / occ_rate:.2f}x")
    return {"robots": field_occ.robots_count, "robot_steps_per_s": occ_rate,
            "rooms_robot_steps_per_s": rooms_beside, "rooms_vs": rooms_beside / occ_rate,
            "repeats": occ_s, "live": all(c["live"] for c in occ_s)}


def _reference(s: _Setup, window_rate: float) -> dict:
    """The reference mind step (plain numpy) on the kernel's window; positions compared."""
    ref_rep, ref = [], None
    for r in range(s.repeats):
        ref = _engine(s.sc, s.envs, s.rules, mode="reference")
        _, c = _live_window(ref, s.ref_steps)
        ref_rep.append(c)
        s.report(f"reference repeat {r + 1}: {c['seconds']:.3f} s; {_fmt_live(c)}")
    t_ref = min(c["seconds"] for c in ref_rep)
    ref_rate = s.rate(s.n, t_ref, s.ref_steps)
    same = bool(np.array_equal(ref.pos, _replay_positions(s.sc, s.envs, s.rules, s.ref_steps)))
    s.report(f"reference: {s.envs} envs x {s.n} robots x {s.ref_steps} steps in {t_ref:.2f} s "
             f"(best of {s.repeats}) = {ref_rate / 1e3:.1f} k robot-steps/s; kernel on the "
             f"same window {window_rate / 1e6:.2f} M/s; ratio {window_rate / ref_rate:.0f}x; "
             f"identical positions: {same}")
    return {"reference_robot_steps_per_s": ref_rate, "ratio": window_rate / ref_rate,
            "reference_identical": same, "reference_repeats": ref_rep}


def _scale_rows(s: _Setup, scale, scale_steps: int, full_rate: float) -> list[dict]:
    """Large lattices: steps/s on one thread (the fused step) and the cost per
    robot-step against the 40-robot field; beside each repeat, the same window on every
    thread through the wide step (``world.kernel.wide``, whatever the engine would pick)."""
    import numba

    rows, per_robot_40, every = [], 1.0 / full_rate, numba.config.NUMBA_NUM_THREADS
    for big in scale:
        reps, wide = _scale_repeats(big, scale_steps, s.rules, s.repeats, every)
        for r, (c, w) in enumerate(zip(reps, wide)):
            s.report(f"scale {big} repeat {r + 1}: {c['seconds']:.3f} s, on {every} threads "
                     f"(wide step) {w['seconds']:.3f} s; {_fmt_live(c)}")
        t, tw = min(c["seconds"] for c in reps), min(c["seconds"] for c in wide)
        rate, sps = big * scale_steps / t, scale_steps / t
        rows.append({
            "robots": big, "obstacles": 100, "steps": scale_steps,
            "robot_steps_per_s": rate, "steps_per_s": sps,
            "cost_vs_40": (1.0 / rate) / per_robot_40,
            "wide_threads": every, "wide_steps_per_s": scale_steps / tw,
            "wide_vs_one_thread": t / tw,
            "wide_identical": all(c["final"] == w["final"] for c, w in zip(reps, wide)),
            "repeats": [_public(c) for c in reps], "wide_repeats": [_public(c) for c in wide],
            "live": all(c["live"] for c in reps + wide),
        })
        s.report(f"scale: {big} robots x 100 obstacles: {sps:.0f} steps/s, "
                 f"{rate / 1e6:.2f} M robot-steps/s, cost per robot-step "
                 f"{(1.0 / rate) / per_robot_40:.2f}x that at 40 robots (best of {s.repeats}); "
                 f"on {every} threads (wide step) {scale_steps / tw:.0f} steps/s, "
                 f"{t / tw:.2f}x")
    return rows


def _public(check: dict) -> dict:
    return {k: v for k, v in check.items() if k != "final"}


def _replay_positions(sc, envs, rules, steps):
    eng = _engine(sc, envs, rules)
    for _ in range(steps):
        eng.step()
    return eng.pos


def _scale_repeats(n: int, steps: int, rules, repeats: int, every: int):
    """``repeats`` timed windows of ``steps`` steps, each on a fresh engine and lattice:
    on one thread, and right after it the same window on ``every`` threads through the
    wide step. Each window's check carries its final positions' digest (``final``)."""
    import hashlib

    import numba

    from world.engine import BatchEngine

    sc = scale_world(n, steps + 10)
    one, wide, before = [], [], numba.get_num_threads()
    try:
        for _ in range(repeats):
            for threads, out in ((1, one), (every, wide)):
                numba.set_num_threads(threads)
                eng = BatchEngine(sc, [7], rules, kernel_step="wide" if out is wide else "fused")
                eng.pos[0] = lattice(n, sc.R, np.random.default_rng(7))
                eng.step()  # first step of this size: buffers, grids, a compile (untimed)
                check = _live_window(eng, steps)[1]
                check["final"] = hashlib.sha256(eng.pos.tobytes()).hexdigest()
                out.append(check)
    finally:
        numba.set_num_threads(before)
    return one, wide
