"""Chapter 8's experiments (§8.4.3-8.4.5) in emulation: formations and the obstacle reflex.

Every robot is an in-process :class:`firmware_bridge.emulator.Emulator` (no pty): its
``handle(SetPower(...))``, ``advance(dt)`` and ``read_raw()`` are the bridge's own
kinematics (exact arcs, 50 cm/s at 100 %, 20 cm wheel base) and ray-cast GP2D12s.
Deterministic per seed. Units: cm, s, rad (positive = left), % motor power.

Formations (Figs 8.8-8.11): the leader drives straight, turns gently left, drives
straight. Each follower gets a trilateration fix every ``trilat_every`` control periods
(the leader's relative x, y, Gaussian ``noise_cm``; its heading as broadcast over the
RF link, ``heading_noise_deg``), kept between fixes with its own odometry. The force is
a Hooke spring ``k_spring * d`` toward the slot (``d`` in cm) plus a constant goal force
along the leader's heading (AP-lite's goal force, so a soft spring needs no big lag),
through Fig 8.5's ``v = FR*v + F`` and turn function into
:func:`firmware_bridge.aplite.velocity_to_powers`. Decisions: the slots (Figs 8.8 / 8.10
are pictures) and the heading broadcast (the goal force needs the leader's heading).

Obstacle reflex (Figs 8.12-8.17): :class:`firmware_bridge.aplite.APLite` on one
emulated robot; an obstacle on the right, on the left, dead ahead, and a wall (a 20 m
circle: flat to 0.1 cm over the sensors' view). The halting rates run through the
experiment layer (:mod:`observer.experiments.layer`); the pictures and tables are
:mod:`observer.experiments.maxelbot_report`'s.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from firmware_bridge import aplite, gp2d12
from firmware_bridge.aplite import APLite, APLiteParams, turn_function, velocity_to_powers
from firmware_bridge.emulator import Emulator
from firmware_bridge.protocol import SetPower
from observer.experiments.layer import Experiment, binomial, run

SLOTS_CM = {  # slot of (follower 1, follower 2) in the leader's frame: x forward, y left, cm
    "triangular": ((-60.0, 60.0), (-60.0, -60.0)),  # behind-left, behind-right
    "linear": ((-60.0, 0.0), (-120.0, 0.0)),  # in line behind the leader
}
FOLLOWER_NAMES = {"triangular": ("F1 (left)", "F2 (right)"),
                  "linear": ("F1 (60 cm behind)", "F2 (120 cm behind)")}
FIGURES = {"triangular": "8.9", "linear": "8.11"}


@dataclass(frozen=True)
class FormationConfig:
    """Parameters of the formation runs (units in the comments)."""

    dt_s: float = 0.1  # control period of every robot, s (10 Hz)
    trilat_every: int = 2  # a trilateration fix every N control periods (5 Hz)
    noise_cm: float = 2.0  # sigma of each fix's relative x and y, cm
    heading_noise_deg: float = 2.0  # sigma of the leader's broadcast heading, degrees
    leader_power: int = 50  # leader's power on the straight, % (thesis: at most 70)
    turn_delta: int = 4  # leader's right minus left power in the turn, % (R = 2.5 m)
    straight_s: float = 15.0  # the leader drives straight this long, s, then turns ...
    turn_s: float = 20.0  # ... left for this long, s, then straight again
    k_spring: float = 2.5  # Hooke's constant of the slot spring, % power per cm
    goal_force: float = 20.0  # constant pull along the leader's heading, % power
    fr: float = 0.5  # AP-lite's friction FR (Fig 8.5)
    alpha: float = 0.5  # AP-lite's turn factor (Fig 8.5 uses 1.0 on the leader)
    maxspeed: int = 90  # followers' power cap, % (thesis: followers run above 70)
    start_error_cm: tuple = (20.0, 35.0)  # initial distance from the slot, uniform, cm
    start_heading_deg: float = 15.0  # initial heading error, uniform +-, degrees
    settle_cm: float = 10.0  # settled: the first 1 s mean error below this, cm


def _rot(th: float) -> np.ndarray:
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


def leader_powers(t: float, cfg: FormationConfig) -> tuple[int, int]:
    """The leader's ``(left, right)`` % power at time ``t`` s: straight, left turn, straight."""
    p = cfg.leader_power
    if cfg.straight_s <= t < cfg.straight_s + cfg.turn_s:
        return p - cfg.turn_delta // 2, p + cfg.turn_delta - cfg.turn_delta // 2
    return p, p


def slot_world(leader_pose, offset) -> np.ndarray:
    """World position (cm) of a slot ``offset`` (leader frame, cm) for a leader pose."""
    x, y, th = leader_pose
    return np.array([x, y]) + _rot(th) @ np.asarray(offset, dtype=float)


class Follower:
    """One follower: trilateration fixes of the leader -> spring force -> motor powers."""

    def __init__(self, emu: Emulator, offset, cfg: FormationConfig, rng: np.random.Generator):
        self.emu, self.offset, self.cfg, self.rng = emu, np.asarray(offset, float), cfg, rng
        self.v = 0.0  # AP-lite's current_velocity, % power (starts at rest)
        self.leader_est: tuple | None = None  # (x, y, heading) in the odometry frame

    def fix(self, leader_pose) -> None:
        """A trilateration fix: the leader's relative position and broadcast heading, noisy."""
        x, y, th = self.emu.pose
        rel = _rot(-th) @ (np.array(leader_pose[:2]) - (x, y))
        rel = rel + self.rng.normal(0.0, self.cfg.noise_cm, 2)  # what the board measures
        dth = leader_pose[2] - th + self.rng.normal(0.0, math.radians(self.cfg.heading_noise_deg))
        p = np.array([x, y]) + _rot(th) @ rel  # kept in the odometry frame between fixes
        self.leader_est = (p[0], p[1], th + dth)

    def command(self) -> tuple[int, int]:
        """Fig 8.5 with the slot spring as the force: ``(left, right)`` % power."""
        if self.leader_est is None:
            return 0, 0
        c = self.cfg
        x, y, th = self.emu.pose
        d = _rot(-th) @ (slot_world(self.leader_est, self.offset) - (x, y))  # cm, own frame
        rel_h = self.leader_est[2] - th
        fx = c.k_spring * d[0] + c.goal_force * math.cos(rel_h)
        fy = c.k_spring * d[1] + c.goal_force * math.sin(rel_h)
        vx, vy = c.fr * self.v + fx, fy  # vx = FR * v + delta_vx (STEP = mass = 1)
        if abs(math.atan2(vy, vx)) > math.pi / 2.0:  # backward: a Maxelbot stops
            self.v = 0.0
            return 0, 0
        self.v = math.hypot(vx, vy)
        return velocity_to_powers(self.v, turn_function(math.atan2(fy, fx)), c.alpha, c.maxspeed)


def _formation_run(name: str, cfg: FormationConfig, steps: int, rng: np.random.Generator):
    leader = Emulator(pose=(0.0, 0.0, 0.0))
    followers = []
    for off in SLOTS_CM[name]:
        a = rng.uniform(-math.pi, math.pi)
        start = slot_world((0.0, 0.0, 0.0), off) + rng.uniform(*cfg.start_error_cm) * np.array(
            [math.cos(a), math.sin(a)])
        th = math.radians(rng.uniform(-cfg.start_heading_deg, cfg.start_heading_deg))
        followers.append(Follower(Emulator(pose=(start[0], start[1], th)), off, cfg, rng))
    err = np.empty((2, steps, 2))  # along-track x, cross-track y of follower - slot, cm
    traj = np.empty((3, steps, 3))  # x, y cm, heading rad
    for n in range(steps):
        lp = leader.pose
        traj[0, n] = lp
        for i, f in enumerate(followers):
            traj[i + 1, n] = f.emu.pose
            err[i, n] = _rot(-lp[2]) @ (np.array(f.emu.pose[:2]) - slot_world(lp, f.offset))
            if n % cfg.trilat_every == 0:
                f.fix(lp)
        leader.handle(SetPower(*leader_powers(n * cfg.dt_s, cfg)))
        for f in followers:
            f.emu.handle(SetPower(*f.command()))
        for emu in (leader, *(f.emu for f in followers)):
            emu.advance(cfg.dt_s)
    return err, traj


def _summary(err: np.ndarray, cfg: FormationConfig) -> list[dict]:
    """Per follower, pooled over runs: settle time (s: the end of the first 1 s window whose
    mean error is below ``settle_cm``); from then on the error (cm): mean, p95, max,
    above_pct (% of the time above settle_cm), by the leader's phase (straight, turn),
    x_mean_cm (along-track, signed), y_sd_cm (cross-track spread); final_cm (last 1 s)."""
    mag = np.hypot(err[..., 0], err[..., 1])  # (runs, 2, steps)
    win = max(1, round(1.0 / cfg.dt_s))
    t = np.arange(mag.shape[2]) * cfg.dt_s
    turn = (t >= cfg.straight_s) & (t < cfg.straight_s + cfg.turn_s)
    rows = []
    for i in range(mag.shape[1]):
        settle, keep = [], np.zeros(mag[:, i].shape, bool)
        for r in range(mag.shape[0]):
            smooth = np.convolve(mag[r, i], np.ones(win) / win, mode="valid")
            below = np.flatnonzero(smooth < cfg.settle_cm)
            k = below[0] + win - 1 if below.size else mag.shape[2] // 2  # else: last half
            settle.append(t[k] if below.size else math.nan)
            keep[r, k:] = True
        a, ex, ey, tn = mag[:, i][keep], err[:, i, :, 0][keep], err[:, i, :, 1][keep], \
            np.broadcast_to(turn, keep.shape)[keep]
        st = np.asarray(settle)
        rows.append({
            "follower": i + 1, "initial_cm": float(mag[:, i, 0].mean()),
            "settle_s_mean": float(np.nanmean(st)) if np.isfinite(st).any() else math.nan,
            "settle_s_max": float(np.max(st)),  # NaN if any run never settled
            "settled_runs": int(np.isfinite(st).sum()),
            "mean_cm": float(a.mean()), "p95_cm": float(np.percentile(a, 95)),
            "max_cm": float(a.max()), "above_pct": float(100.0 * (a > cfg.settle_cm).mean()),
            "final_cm": float(mag[:, i, -win:].mean()),
            "straight_mean_cm": float(a[~tn].mean()) if (~tn).any() else math.nan,
            "turn_mean_cm": float(a[tn].mean()) if tn.any() else math.nan,  # NaN: no turn
            "x_mean_cm": float(ex.mean()),  # signed along-track error: < 0 lags behind
            "y_sd_cm": float(ey.std()),  # cross-track spread (the thesis' Y oscillation)
        })
    return rows


def run_formations(runs: int = 10, seed: int = 1, steps: int = 500,
                   formations=("triangular", "linear"),
                   cfg: FormationConfig = FormationConfig()) -> dict:
    """Figs 8.8-8.11: ``runs`` runs of each formation, ``steps`` control periods each.

    Returns ``{name: {"t": (steps,) s, "error": (runs, 2, steps) cm, "xy": (runs, 2, steps,
    2) cm follower - slot in the leader's frame, "trajectory": (3, steps, 3) run 0's leader,
    F1, F2 (x cm, y cm, heading rad), "summary": [per follower, see _summary]}}``.
    """
    out: dict = {"config": asdict(cfg), "runs": runs, "seed": seed, "steps": steps}
    for name in formations:
        fi = list(SLOTS_CM).index(name)  # the seed of a run does not depend on the others
        both = [_formation_run(name, cfg, steps, np.random.default_rng([seed, fi, r]))
                for r in range(runs)]
        xy = np.stack([e for e, _ in both])
        out[name] = {"t": np.arange(steps) * cfg.dt_s, "xy": xy,
                     "error": np.hypot(xy[..., 0], xy[..., 1]), "trajectory": both[0][1],
                     "summary": _summary(xy, cfg)}
    return out


# --- obstacle reflex (Figs 8.12-8.17) -------------------------------------------------
REFLEX_CASES = {  # name: (obstacles (x, y, r) cm, the thesis' figures); robot at (0, 0, 0)
    "right": (((120.0, -40.0, 15.0),), "8.12, 8.15"),
    "left": (((120.0, 40.0, 15.0),), "8.13, 8.16"),
    "ahead": (((100.0, 0.0, 20.0),), "8.14, 8.17"),
    "wall": (((2100.0, 0.0, 2000.0),), "8.14"),  # a flat wall 100 cm ahead
}
BODY_RADIUS_CM = 10.0  # the emulator's front arc; contact when an obstacle is closer


def _reflex_case(obstacles, seed: int, duration_s: float, dt_s: float, noise: float,
                 params: APLiteParams) -> dict:
    emu, ap = Emulator(obstacles, noise=noise, seed=seed), APLite(params)
    obs, n = np.asarray(obstacles, dtype=float), round(duration_s / dt_s)
    raw, powers, pose = np.empty((n, 4), int), np.empty((n, 2), int), np.empty((n, 3))
    for k in range(n):
        raw[k] = emu.read_raw()
        powers[k] = ap.step(raw[k])
        pose[k] = emu.pose
        emu.handle(SetPower(*(int(p) for p in powers[k])))
        emu.advance(dt_s)
    rel = pose[:, None, :2] - obs[None, :, :2]
    clear = (np.hypot(rel[..., 0], rel[..., 1]) - obs[None, :, 2]).min(axis=1)
    return {"t": np.arange(n) * dt_s, "raw": raw, "powers": powers, "pose": pose,
            "clearance_cm": clear, "obstacles": obs}


def _reflex_checks(name: str, c: dict, dt_s: float) -> dict:
    """The thesis' qualitative behaviour (§8.4.1, §8.4.4) as booleans, plus the numbers."""
    raw, left, right, head = c["raw"], c["powers"][:, 0], c["powers"][:, 1], c["pose"][:, 2]
    seen = raw > gp2d12.IGNORE_AT_OR_BELOW
    out = {"cruise_70": bool((c["powers"][:10] == 70).all(axis=1).any()),  # in the first 0.5 s
           "no_contact": bool(c["clearance_cm"].min() > BODY_RADIUS_CM),
           "min_left": int(left.min()), "min_right": int(right.min()),
           "final_heading_deg": float(np.degrees(head[-1]))}
    if name in ("right", "left"):
        s, slow, fast = (seen[:, 0], left, right) if name == "right" else (seen[:, 3], right, left)
        out["motor_drops"] = bool(s.any() and (slow[s] < fast[s]).mean() > 0.5
                                  and slow[s].min() < 70)
        sign = 1.0 if name == "right" else -1.0  # right obstacle: turn left (heading > 0)
        out["turns_away"] = bool(sign * out["final_heading_deg"] > 10.0)
    else:
        moving = np.flatnonzero(c["powers"].sum(axis=1) > 0)
        halted = moving.size and moving[-1] + 1 < len(left)
        out["halts"] = bool(halted and len(left) - moving[-1] - 1 >= round(1.0 / dt_s))
        out["high_at_halt"] = bool(out["halts"] and seen[-1, [1, 2]].all())  # S1 and S2
        out["halt_distance_in"] = (float((c["clearance_cm"][-1] - BODY_RADIUS_CM) / 2.54)
                                   if halted else math.nan)  # robot front to the obstacle
    out["min_clearance_cm"] = float(c["clearance_cm"].min())
    out["ok"] = all(v for v in out.values() if isinstance(v, bool))
    return out


def run_reflex(seed: int = 1, duration_s: float = 6.0, dt_s: float = 0.05, noise: float = 2.0,
               params: APLiteParams = aplite.DEFAULT, cases=tuple(REFLEX_CASES)) -> dict:
    """Figs 8.12-8.17: one run per case, AP-lite (``params``) at ``1 / dt_s`` Hz, ``noise``
    A/D counts on the raw readings. Returns ``{case: {"t": (n,) s, "raw": (n, 4) S0..S3 counts,
    "powers": (n, 2) left, right %, "pose": (n, 3) cm, cm, rad, "clearance_cm": (n,)
    robot centre to the obstacle's surface, "figures", "checks"}}``. Checks: cruise_70,
    no_contact; right/left: motor_drops (the opposite motor slows while S0 / S3 sees),
    turns_away (> 10 degrees); ahead/wall: halts (0 % for >= 1 s at the end),
    high_at_halt (S1 and S2 see it at the halt); ``ok``: all of them.
    """
    out = {}
    for name in cases:
        (obstacles, figs), i = REFLEX_CASES[name], list(REFLEX_CASES).index(name)  # own seed
        c = _reflex_case(obstacles, seed * 101 + i, duration_s, dt_s, noise, params)
        c["figures"], c["checks"] = figs, _reflex_checks(name, c, dt_s)
        out[name] = c
    return out


STOP_RULES = {"Fig 8.5": APLiteParams(),  # as written
              "net force < 0": APLiteParams(stop_when_fx_negative=True)}  # §8.4.4's words


@dataclass(frozen=True)
class HaltCell:
    """One cell of the halting rates: a case in front of the robot, a stopping rule (a
    key of ``STOP_RULES``) and the noise on the raw readings (A/D counts)."""

    case: str
    rule: str
    noise: float

    @property
    def label(self) -> str:
        return f"{self.case}, {self.rule}, noise {self.noise:g}"


def halt_runs(cell: HaltCell, seeds: list[int]) -> dict:
    """The experiment layer's ``run``: one reflex run of the cell per seed; ``(runs,)``
    ``halted`` and ``contact`` (0 or 1)."""
    ch = [run_reflex(s, noise=cell.noise, params=STOP_RULES[cell.rule],
                     cases=(cell.case,))[cell.case]["checks"] for s in seeds]
    return {"halted": np.array([c["halts"] for c in ch], np.int64),
            "contact": np.array([not c["no_contact"] for c in ch], np.int64)}


def halt_rates(seeds: int = 10, seed: int = 1, noises=(0.0, 1.0, 2.0)) -> list[dict]:
    """Halts in front of the post / the wall over ``seeds`` runs (seeds ``seed`` ..
    ``seed + seeds - 1``), per noise (A/D counts) and stopping rule (Fig 8.5 as written;
    §8.4.4's "net force negative": stop_when_fx_negative), through the experiment layer;
    each rate with its binomial standard error."""
    cells = [HaltCell(case, rule, noise) for rule in STOP_RULES for noise in noises
             for case in ("ahead", "wall")]
    exp = Experiment("halting", halt_runs, cells, ("halted", "contact"), runs=seeds,
                     seeds=tuple(seed + s for s in range(seeds)), chunk=seeds)
    result = run(exp)
    rows = []
    for c in cells:
        v = result.values[c.label]
        halted, contact = int(v["halted"].sum()), int(v["contact"].sum())
        rate, se = binomial(halted, seeds)
        rows.append({"case": c.case, "rule": c.rule, "noise": c.noise, "runs": seeds,
                     "halted": halted, "contact": contact, "halt_rate": rate, "halt_se": se})
    return rows
