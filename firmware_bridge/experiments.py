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
circle: flat to 0.1 cm over the sensors' view).
"""

from __future__ import annotations

import csv
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from firmware_bridge import aplite, gp2d12
from firmware_bridge.aplite import APLite, APLiteParams, turn_function, velocity_to_powers
from firmware_bridge.emulator import Emulator
from firmware_bridge.protocol import SetPower

SLOTS_CM = {  # slot of (follower 1, follower 2) in the leader's frame: x forward, y left, cm
    "triangular": ((-60.0, 60.0), (-60.0, -60.0)),  # behind-left, behind-right
    "linear": ((-60.0, 0.0), (-120.0, 0.0)),  # in line behind the leader
}
FOLLOWER_NAMES = {"triangular": ("F1 (left)", "F2 (right)"),
                  "linear": ("F1 (60 cm behind)", "F2 (120 cm behind)")}
FIGURES = {"triangular": "8.9", "linear": "8.11"}
COLORS, SENSOR_COLORS = ("tab:blue", "tab:orange"), ("tab:red", "tab:orange", "tab:green", "C0")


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


def halt_rates(seeds: int = 10, seed: int = 1, noises=(0.0, 1.0, 2.0)) -> list[dict]:
    """Halts in front of the post / the wall over ``seeds`` runs, per noise (A/D counts) and
    stopping rule (Fig 8.5 as written; §8.4.4's "net force negative": stop_when_fx_negative)."""
    rows = []
    for rule, p in (("Fig 8.5", APLiteParams()),
                    ("net force < 0", APLiteParams(stop_when_fx_negative=True))):
        for noise in noises:
            for name in ("ahead", "wall"):
                ch = [run_reflex(seed + s, noise=noise, params=p, cases=(name,))[name]["checks"]
                      for s in range(seeds)]
                rows.append({"case": name, "rule": rule, "noise": noise, "runs": seeds,
                             "halted": sum(c["halts"] for c in ch),
                             "contact": sum(not c["no_contact"] for c in ch)})
    return rows


# --- output -------------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _style(ax, title: str, size: int = 9, **legend) -> None:
    ax.set_title(title, fontsize=size)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, **legend)


def _save(fig, path) -> Path:
    fig.tight_layout()
    fig.savefig(path)
    _plt().close(fig)
    return Path(path)


def plot_formation(name: str, res: dict, cfg: FormationConfig, path: Path) -> Path:
    """Fig 8.9 / 8.11: follower error over time (mean, min-max over runs), components, paths."""
    plt = _plt()
    f = res[name]
    t, err, xy, runs = f["t"], f["error"], f["xy"], f["error"].shape[0]
    fig = plt.figure(figsize=(13, 6.5), dpi=110)
    gs = fig.add_gridspec(2, 2, width_ratios=(1.7, 1))
    ax0, ax1, ax2 = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[1, 0]), fig.add_subplot(gs[:, 1])
    for ax in (ax0, ax1):
        if cfg.straight_s < t[-1]:
            ax.axvspan(cfg.straight_s, min(t[-1], cfg.straight_s + cfg.turn_s), color="0.92",
                       zorder=0, label="leader turning")
    for i, label in enumerate(FOLLOWER_NAMES[name]):
        e = err[:, i]
        ax0.fill_between(t, e.min(0), e.max(0), color=COLORS[i], alpha=0.2, lw=0)
        ax0.plot(t, e.mean(0), color=COLORS[i], label=f"{label}: mean, min-max band")
        ax1.plot(t, xy[:, i, :, 0].mean(0), color=COLORS[i], label=f"{label} x (along)")
        ax1.plot(t, xy[:, i, :, 1].mean(0), color=COLORS[i], ls="--", label=f"{label} y (across)")
    ax0.axhline(cfg.settle_cm, color="0.4", ls=":", lw=1, label=f"settled: {cfg.settle_cm:g} cm")
    ax0.set(ylim=(0, min(40.0, float(err.max()) * 1.05)), xlim=(t[0], t[-1]),
            ylabel="distance from slot (cm)")
    _style(ax0, f"Fig {FIGURES[name]} (emulated): {name} formation, {runs} runs", 11,
           ncol=2, loc="upper right")
    ax1.axhline(0, color="0.3", lw=0.8)
    ax1.set(ylim=(-15, 15), xlim=(t[0], t[-1]), xlabel="time (s)",
            ylabel="follower - slot, leader frame (cm)\nmean over runs")
    _style(ax1, "", ncol=2, loc="upper right")
    tr = f["trajectory"]
    for k, (label, color) in enumerate(zip(("leader", *FOLLOWER_NAMES[name]), ("k", *COLORS))):
        ax2.plot(tr[k, :, 0], tr[k, :, 1], color=color, lw=1.2, label=label)
        ax2.plot(*tr[k, 0, :2], "o", color=color, ms=4)
    for n in range(0, len(t), max(1, len(t) // 8)):  # slots at a few instants
        for off in SLOTS_CM[name]:
            ax2.plot(*slot_world(tr[0, n], off), "x", color="0.4", ms=5)
    ax2.plot([], [], "x", color="0.4", label="slots (every 1/8 run)")
    ax2.set_aspect("equal", "datalim")
    ax2.set(xlabel="x (cm)", ylabel="y (cm)")
    _style(ax2, "paths of run 0 (o: start)", 10, loc="upper left")
    return _save(fig, path)


def plot_reflex(res: dict, path: Path) -> Path:
    """Figs 8.12-8.17 from :func:`run_reflex`'s four cases: per case raw S0..S3 over the
    motor powers; the scatter plots of Figs 8.15-8.17 (all cases pooled); the paths."""
    plt = _plt()
    names = list(res)
    fig, axs = plt.subplots(3, len(names), figsize=(4.2 * len(names), 10), dpi=100)
    for j, name in enumerate(names):
        c, ch, a, b = res[name], res[name]["checks"], axs[0, j], axs[1, j]
        for s in range(4):
            a.plot(c["t"], c["raw"][:, s], color=SENSOR_COLORS[s], label=f"S{s}")
        b.plot(c["t"], c["powers"][:, 0], color="tab:purple", label="left motor")
        b.plot(c["t"], c["powers"][:, 1], color="tab:brown", ls="--", label="right motor")
        ok = "as the thesis" if ch["ok"] else "NOT as the thesis"
        if "halts" in ch and not ch["halts"]:
            ok += f": no halt, turned {ch['final_heading_deg']:.0f} deg"
        a.set(ylabel="raw GP2D12 reading (A/D)", ylim=(-10, max(250, 1.1 * c["raw"].max())))
        _style(a, f"{name} (Figs {c['figures']})\n{ok}", 10, loc="upper right")
        b.set(ylabel="motor power (%)", ylim=(-5, 80), xlabel="time (s)")
        _style(b, "", loc="upper right")
    raw, pw = (np.concatenate([res[n][k] for n in names]) for k in ("raw", "powers"))
    inches = gp2d12.raw_to_inches(raw)
    mid = np.where(np.isfinite(inches[:, 1:3]).all(1), inches[:, 1:3].mean(1), np.inf)
    for j, (d, p, title) in enumerate((
            (inches[:, 0], pw[:, 0], "Fig 8.15: S0 (right) vs left motor"),
            (inches[:, 3], pw[:, 1], "Fig 8.16: S3 (left) vs right motor"),
            (mid, pw.mean(1), "Fig 8.17: mean S1, S2 vs mean power"))):
        ax, ok = axs[2, j], np.isfinite(d)
        ax.scatter(d[ok], p[ok], s=10, alpha=0.6)
        ax.axvline(30, color="0.4", ls=":", lw=1, label="RANGE 30 in")
        ax.set(xlim=(0, 35), ylim=(-5, 80), xlabel="distance to obstacle (in)", ylabel="power (%)")
        _style(ax, f"{title}, all cases")
    ax = axs[2, 3]
    for name in names:
        c = res[name]
        (line,) = ax.plot(c["pose"][:, 0], c["pose"][:, 1], label=name)
        for x, y, r in c["obstacles"]:
            ax.add_patch(plt.Circle((x, y), r, ec=line.get_color(), fc="none", lw=1.5))
    ax.set(xlim=(-10, 200), ylim=(-110, 110), xlabel="x (cm)", ylabel="y (cm)", aspect="equal")
    _style(ax, "paths and obstacles (wall at x = 100)")
    return _save(fig, path)


THESIS_SAYS = {  # §8.4.3: the follower errors are plots only (no numbers in the text)
    ("triangular", 1): "no number (Fig 8.9 plot); more Y oscillation (blamed on hardware)",
    ("triangular", 2): "no number (Fig 8.9 plot); 'maintain their position consistently'",
    ("linear", 1): "no number (Fig 8.11 plot); mean X error smaller than F2's",
    ("linear", 2): "no number; larger mean X error (blamed on hardware / signal); Y fine",
    "right": "S0 high -> less power to the left motor, down to 0 %; turns left",
    "left": "S3 high -> less power to the right motor, down to 0 %; turns right",
    "ahead": "S1 and S2 high -> net force negative -> halt",
    "wall": "'stopping behavior when all sensors detect an obstacle in front' (Fig 8.7)",
}


def _f(v) -> str:
    if isinstance(v, bool) or v is None:
        return {True: "yes", False: "no", None: "-"}[v]
    return ("-" if math.isnan(v) else f"{v:.1f}") if isinstance(v, float) else str(v)


def _row(*cells) -> str:
    return "| " + " | ".join(_f(c) for c in cells) + " |"


def _clean(v):
    return None if isinstance(v, float) and math.isnan(v) else v


def write_results(out_dir, runs: int = 10, seed: int = 1, steps: int = 500,
                  quick: bool = False) -> dict:
    """Run both experiments and write the PNGs, ``maxelbot.csv`` and ``maxelbot.md``.

    ``quick``: 2 runs of 250 steps (25 s), 3 seeds per halting cell. Returns
    ``{"out", "files", "formations": {name: summary}, "reflex": {case: checks},
    "halt_rates": [...]}`` (JSON-ready: NaN -> None).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs, steps = (2, min(steps, 250)) if quick else (runs, steps)
    cfg = FormationConfig()
    form = run_formations(runs, seed, steps, cfg=cfg)
    reflex, halts = run_reflex(seed), halt_rates(3 if quick else 10, seed)
    files = [plot_formation(n, form, cfg, out / f"fig-{FIGURES[n]}-{n}.png") for n in SLOTS_CM]
    files.append(plot_reflex(reflex, out / "fig-8.12-8.17-reflex.png"))
    md = ["# Chapter 8 in emulation: formations and the obstacle reflex", "",
          f"Formations: {runs} runs each (seed {seed}), {steps} steps of {cfg.dt_s} s; leader "
          f"{cfg.leader_power} % for {cfg.straight_s:g} s, a left turn (R about 2.5 m) for "
          f"{cfg.turn_s:g} s, straight; fixes at {1 / (cfg.dt_s * cfg.trilat_every):g} Hz, sigma "
          f"{cfg.noise_cm:g} cm; followers capped at {cfg.maxspeed} %, start "
          f"{cfg.start_error_cm[0]:g}-{cfg.start_error_cm[1]:g} cm off the slot. Settled: the "
          f"first 1 s mean error below {cfg.settle_cm:g} cm; errors (cm) from then on, pooled; "
          "'above': % of that time over the bound. The thesis states no error numbers (Figs "
          "8.9 / 8.11 are plots, Figs 8.8 / 8.10 pictures; our slots 60 cm behind and to each "
          "side, or 60 and 120 cm behind); it states 10 runs per formation, leader at most 70 %"
          " power, followers above 70 %, outdoors on grass (ours: ideal kinematics).", "",
          _row("formation", "follower", "start", "settle s (mean / max)", "mean", "p95", "max",
               "above %", "straight / turn mean", "x mean (along)", "y sd (across)", "thesis"),
          "|---" * 12 + "|"]
    rows = [("section", "name", "item", "key", "value")]
    for name in SLOTS_CM:
        for r in form[name]["summary"]:
            label = FOLLOWER_NAMES[name][r["follower"] - 1]
            g = {k: _f(v) for k, v in r.items()}
            md.append(_row(name, label, g["initial_cm"], f"{g['settle_s_mean']} / "
                           f"{g['settle_s_max']}", g["mean_cm"], g["p95_cm"], g["max_cm"],
                           g["above_pct"], f"{g['straight_mean_cm']} / {g['turn_mean_cm']}",
                           g["x_mean_cm"], g["y_sd_cm"], THESIS_SAYS[(name, r["follower"])]))
            rows += [("formation", name, label, k, v) for k, v in r.items()]
    md += ["", "## Obstacle reflex (Figs 8.12-8.17)", "",
           "AP-lite (Fig 8.5), 2 A/D counts of noise, 20 Hz, 6 s per case. The thesis: 70 % "
           "with nothing seen, a motor at 0 % in hard turns, RANGE 30 in, raw 0..~550 (plotted"
           " + 200; ours as read), 15 minutes of outdoor data.", "",
           _row("case", "figs", "cruise 70/70", "min left %", "min right %", "final heading deg",
                "halts", "halt distance in", "min clearance cm", "as the thesis", "thesis says"),
           "|---" * 11 + "|"]
    for name, c in reflex.items():
        ch = c["checks"]
        md.append(_row(name, c["figures"], *(ch.get(k) for k in (
            "cruise_70", "min_left", "min_right", "final_heading_deg", "halts",
            "halt_distance_in", "min_clearance_cm", "ok")), THESIS_SAYS[name]))
        rows += [("reflex", name, "", k, v) for k, v in ch.items()]
    md += ["", "Halting is an unstable balance in emulation: with any left/right asymmetry the "
           "robot turns before the net force goes negative (a wall turns it away along the "
           "wall). Halted runs per stopping rule and noise (A/D counts):", "",
           _row("case", "stopping rule", "noise", "halted / runs", "contact"), "|---" * 5 + "|"]
    for h in halts:
        md.append(_row(h["case"], h["rule"], f"{h['noise']:g}", f"{h['halted']} / {h['runs']}",
                       h["contact"]))
        rows.append(("halting", h["case"], h["rule"], f"halted@noise={h['noise']:g}",
                     f"{h['halted']}/{h['runs']}"))
    (out / "maxelbot.md").write_text("\n".join(md) + "\n", encoding="utf-8")
    with open(out / "maxelbot.csv", "w", newline="", encoding="utf-8") as fh:
        csv.writer(fh).writerows(rows)
    files += [out / "maxelbot.csv", out / "maxelbot.md"]
    return {"out": str(out), "files": [str(f) for f in files],
            "formations": {n: [{k: _clean(v) for k, v in r.items()} for r in form[n]["summary"]]
                           for n in SLOTS_CM},
            "reflex": {n: {k: _clean(v) for k, v in c["checks"].items()}
                       for n, c in reflex.items()},
            "halt_rates": halts}
