"""A Maxelbot board emulator serving the bridge protocol on a pty.

Clients connect with the real pyserial path (``pty:<path>``). The emulator answers both
boards (Pong board 3): a differential-drive kinematic robot driven by SetPower / Stop,
a motor watchdog, odometry, and GP2D12 readings ray-cast against circular obstacles
and walls.

Obstacles are circles ``(x, y, r)``. A wall is a row ``(x1, y1, x2, y2, thickness)``: the
solid capsule of all points within ``thickness / 2`` of the segment (x1, y1)-(x2, y2) (a
zero-length segment is a disc). A sensor reads the nearer of the two along its ray. The
emulator has no collision model: the robot drives through obstacles and walls alike
(a sensor whose origin is inside one reads distance 0).

Units: cm, s, rad (heading counter-clockwise from +x), % power. The robot's sensors sit
on its front arc (``body_radius_cm`` from the centre, at each sensor's angle) and look
along that angle; the angles default to AP-lite's virtual ones.

Time is simulated: :meth:`Emulator.advance` steps it deterministically (tests); with
``realtime=True`` the server thread advances it with the wall clock. The watchdog runs
on the same clock: no SetPower / Stop for ``watchdog_ms`` -> motors off.

Run standalone (real time, prints the pty path, Ctrl-C stops)::

    python -m firmware_bridge.emulator --obstacles "60,0,10;100,40,15" \\
        --walls "0,-30,120,-30,4;120,-30,120,30,4" --noise 2
"""

from __future__ import annotations

import argparse
import math
import os
import select
import threading
import time
import tty

import numpy as np

from firmware_bridge import gp2d12, protocol
from firmware_bridge.aplite import SENSOR_ANGLES_RAD
from firmware_bridge.protocol import (
    Ack,
    Decoder,
    GetOdometry,
    IRReadings,
    Odometry,
    Ping,
    Pong,
    ReadIR,
    SetPower,
    Stop,
)

SUBSTEP_S = 0.01  # integration / watchdog resolution, s
FRAME_GAP_S = 0.05  # a partial frame older than this is dropped as truncated


def _ray_circles(origins: np.ndarray, dirs: np.ndarray, centres: np.ndarray,
                 radii: np.ndarray) -> np.ndarray:
    """``(S, L)`` distance along each unit ray to each circle (inf: miss, 0: inside)."""
    rel = origins[:, None, :] - centres[None, :, :]  # (S, L, 2)
    b = np.einsum("sd,sld->sl", dirs, rel)
    c = np.einsum("sld,sld->sl", rel, rel) - radii[None, :] ** 2
    disc = b * b - c
    root = np.sqrt(np.where(disc >= 0, disc, 0.0))
    t = -b - root  # nearer intersection
    t = np.where(disc >= 0, t, np.inf)
    t = np.where(t < 0, np.where(-b + root >= 0, 0.0, np.inf), t)  # behind, or inside
    return np.where(c <= 0, 0.0, t)  # origin inside the circle


def ray_distances(origins: np.ndarray, dirs: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
    """Distance (cm) along each ray ``(S, 2)`` to the nearest circle ``(L, 3) = x, y, r``.

    ``inf`` where a ray hits nothing; 0 where its origin is inside a circle.
    """
    if len(obstacles) == 0:
        return np.full(len(origins), np.inf)
    return _ray_circles(origins, dirs, obstacles[:, :2], obstacles[:, 2]).min(axis=1)


def ray_capsule_distances(origins: np.ndarray, dirs: np.ndarray,
                          walls: np.ndarray) -> np.ndarray:
    """Distance (cm) along each unit ray ``(S, 2)`` to the nearest wall capsule.

    walls: ``(W, 5) = x1, y1, x2, y2, thickness``; the capsule is every point within
    ``thickness / 2`` of the segment. ``inf`` where a ray hits nothing; 0 where its origin
    is inside a capsule. The hit is the nearest of the ray against the two end discs and
    the two sides (the axis offset by +-thickness/2 along its normal); a zero-length
    segment is just its disc, and a ray parallel to the sides can only hit the discs.
    """
    origins = np.asarray(origins, dtype=np.float64).reshape(-1, 2)
    dirs = np.asarray(dirs, dtype=np.float64).reshape(-1, 2)
    walls = np.asarray(walls, dtype=np.float64).reshape(-1, 5)
    if len(walls) == 0:
        return np.full(len(origins), np.inf)
    a, b, r = walls[:, 0:2], walls[:, 2:4], walls[:, 4] / 2.0
    seg = b - a  # (W, 2)
    length = np.hypot(seg[:, 0], seg[:, 1])
    has_sides = length > 1e-12
    u = seg / np.where(has_sides, length, 1.0)[:, None]  # axis (0 for a point)
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)  # normal
    rel = origins[:, None, :] - a[None, :, :]  # (S, W, 2)
    pu = np.einsum("swd,wd->sw", rel, u)  # origin along the axis
    pn = np.einsum("swd,wd->sw", rel, n)  # origin across it
    du, dn = dirs @ u.T, dirs @ n.T  # (S, W)
    best = np.minimum(_ray_circles(origins, dirs, a, r), _ray_circles(origins, dirs, b, r))
    moving = has_sides[None, :] & (dn != 0.0)  # dn == 0: parallel to the sides
    safe_dn = np.where(moving, dn, 1.0)
    for side in (r, -r):
        # a ray all but parallel to the sides (a subnormal dn) meets them at t = inf:
        # no hit, as intended, so the overflow is not worth a warning
        with np.errstate(over="ignore", invalid="ignore"):
            t = (side[None, :] - pn) / safe_dn
            along = pu + t * du
        hit = moving & (t >= 0.0) & (along >= 0.0) & (along <= length[None, :])
        best = np.minimum(best, np.where(hit, t, np.inf))
    # inside: the origin within r of the segment (closest point clamped to the ends)
    frac = np.clip(pu / np.where(has_sides, length, 1.0)[None, :], 0.0, 1.0)
    frac = np.where(has_sides[None, :], frac, 0.0)
    off = rel - frac[:, :, None] * seg[None, :, :]
    inside = np.einsum("swd,swd->sw", off, off) <= (r * r)[None, :]
    return np.where(inside, 0.0, best).min(axis=1)


class Emulator:
    """Motor board + OAM on a pty. See the module docstring.

    obstacles: iterable of ``(x, y, r)`` cm. walls: iterable of
    ``(x1, y1, x2, y2, thickness)`` cm (capsules; see :func:`ray_capsule_distances`).
    pose: ``(x, y, heading)`` cm, cm, rad.
    noise: std of Gaussian noise added to raw readings, A/D counts (0: exact).
    watchdog_ms: motors off after this long without SetPower / Stop (sim time).
    """

    def __init__(self, obstacles=(), pose=(0.0, 0.0, 0.0), noise: float = 0.0,
                 watchdog_ms: int = 500, *, wheel_base_cm: float = 20.0,
                 max_wheel_speed_cm_s: float = 50.0, ticks_per_cm: float = 10.0,
                 body_radius_cm: float = 10.0, sensor_angles=SENSOR_ANGLES_RAD,
                 report_pose: bool = True, realtime: bool = False, seed: int = 0,
                 walls=()):
        self.obstacles = np.asarray(list(obstacles), dtype=np.float64).reshape(-1, 3)
        self.walls = np.asarray(list(walls), dtype=np.float64).reshape(-1, 5)
        if (self.walls[:, 4] < 0).any():
            raise ValueError("wall thickness must be >= 0")
        self.noise = float(noise)
        self.watchdog_s = watchdog_ms / 1000.0
        self.wheel_base = wheel_base_cm
        self.max_speed = max_wheel_speed_cm_s
        self.ticks_per_cm = ticks_per_cm
        self.body_radius = body_radius_cm
        self.sensor_angles = np.asarray(sensor_angles, dtype=np.float64)
        self.report_pose = report_pose
        self.realtime = realtime
        self._rng = np.random.default_rng(seed)
        self._lock = threading.RLock()
        self._pose = np.array(pose, dtype=np.float64)
        self._powers = (0, 0)
        self._ticks = np.zeros(2)  # left, right (float: fractional ticks accumulate)
        self.t = 0.0  # simulated time, s
        self._last_cmd_t = 0.0
        self.watchdog_tripped = False
        self.decoder = Decoder()
        self.handled = 0  # requests answered
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._master = self._slave = -1
        self.pty_path: str | None = None

    # --- state ------------------------------------------------------------------
    @property
    def pose(self) -> tuple[float, float, float]:
        """``(x_cm, y_cm, heading_rad)``."""
        with self._lock:
            return tuple(float(v) for v in self._pose)

    @property
    def powers(self) -> tuple[int, int]:
        """Applied ``(left, right)`` % power (0 after Stop or the watchdog)."""
        with self._lock:
            return self._powers

    def advance(self, dt: float) -> None:
        """Move the simulated robot ``dt`` seconds (watchdog checked every 10 ms)."""
        with self._lock:
            left_over = float(dt)
            while left_over > 1e-12:
                h = min(SUBSTEP_S, left_over)
                self._substep(h)
                left_over -= h

    def _substep(self, h: float) -> None:
        if self._powers != (0, 0) and self.t - self._last_cmd_t >= self.watchdog_s:
            self._powers = (0, 0)  # no valid motor command for watchdog_ms: motors off
            self.watchdog_tripped = True
        vl, vr = (p / 100.0 * self.max_speed for p in self._powers)
        v, w = (vl + vr) / 2.0, (vr - vl) / self.wheel_base
        x, y, th = self._pose
        if abs(w) < 1e-9:
            x, y = x + v * h * math.cos(th), y + v * h * math.sin(th)
        else:  # exact arc
            x += v / w * (math.sin(th + w * h) - math.sin(th))
            y -= v / w * (math.cos(th + w * h) - math.cos(th))
        th = math.atan2(math.sin(th + w * h), math.cos(th + w * h))
        self._pose[:] = (x, y, th)
        self._ticks += np.array([vl, vr]) * h * self.ticks_per_cm
        self.t += h

    def sensor_distances(self) -> np.ndarray:
        """``(4,)`` cm from each sensor to the nearest obstacle or wall on its ray (inf: none)."""
        with self._lock:
            x, y, th = self._pose
        ang = th + self.sensor_angles
        dirs = np.stack([np.cos(ang), np.sin(ang)], axis=1)
        origins = np.array([x, y]) + self.body_radius * dirs
        return np.minimum(ray_distances(origins, dirs, self.obstacles),
                          ray_capsule_distances(origins, dirs, self.walls))

    def read_raw(self) -> np.ndarray:
        """``(4,)`` raw A/D readings as the OAM would report them now."""
        raw = gp2d12.distance_to_raw(self.sensor_distances()).astype(np.float64)
        if self.noise > 0:  # noise on "nothing" too: AP-lite's <= 30 filter removes it
            raw += self._rng.normal(0.0, self.noise, raw.shape)
        return np.clip(np.rint(raw), 0, gp2d12.RAW_MAX).astype(np.int64)

    # --- protocol ---------------------------------------------------------------
    def handle(self, msg) -> protocol.Message | None:
        """The reply to one decoded request (None for messages a board never answers)."""
        with self._lock:
            if isinstance(msg, (SetPower, Stop)):
                self._powers = (msg.left, msg.right) if isinstance(msg, SetPower) else (0, 0)
                self._last_cmd_t = self.t
                self.watchdog_tripped = False
                return Ack(0, *self._powers, seq=msg.seq)
            if isinstance(msg, GetOdometry):
                return self._odometry(msg.seq)
            if isinstance(msg, ReadIR):
                return IRReadings(tuple(int(r) for r in self.read_raw()), seq=msg.seq)
            if isinstance(msg, Ping):
                return Pong(protocol.BOARD_BOTH, int(self.watchdog_s * 1000), seq=msg.seq)
        return None

    def _odometry(self, seq: int) -> Odometry:
        x, y, th = self._pose
        flags = (protocol.FLAG_POSE_VALID if self.report_pose else 0) | (
            protocol.FLAG_WATCHDOG if self.watchdog_tripped else 0)
        heading = max(-protocol.HEADING_MAX, min(protocol.HEADING_MAX,
                                                 round(th / protocol.HEADING_SCALE)))
        lt, rt = (int(v) for v in np.trunc(self._ticks))
        return Odometry(flags, *self._powers, lt, rt, round(x * 10), round(y * 10), heading,
                        seq=seq)

    # --- server thread ----------------------------------------------------------
    def start(self) -> str:
        """Open the pty, start serving; returns the pty path for ``pty:<path>``."""
        if self._thread is not None:
            return self.pty_path
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo / line editing before a client configures it
        self.pty_path = os.ttyname(self._slave)
        self._stop.clear()
        self._thread = threading.Thread(target=self._serve, name="maxelbot-emulator",
                                        daemon=True)
        self._thread.start()
        return self.pty_path

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the thread (joined with ``timeout`` s) and close the pty. Idempotent."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None
        for fd in (self._master, self._slave):
            if fd >= 0:
                os.close(fd)
        self._master = self._slave = -1

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()

    def _serve(self) -> None:
        last_wall = last_rx = time.monotonic()
        while not self._stop.is_set():
            ready, _, _ = select.select([self._master], [], [], SUBSTEP_S)
            now = time.monotonic()
            if self.realtime:
                self.advance(now - last_wall)
            last_wall = now
            if not ready:
                if self.decoder.pending and now - last_rx > FRAME_GAP_S:
                    self.decoder.flush()
                continue
            try:
                data = os.read(self._master, 4096)
            except OSError:  # EIO while no client holds the slave end: keep serving
                time.sleep(SUBSTEP_S)
                continue
            last_rx = now
            for msg in self.decoder.feed(data):
                reply = self.handle(msg)
                if reply is not None:
                    self._write(protocol.encode(reply))
                    self.handled += 1

    def _write(self, frame: bytes) -> None:
        deadline = time.monotonic() + 0.5  # never block the server on a stuck reader
        while frame and time.monotonic() < deadline and not self._stop.is_set():
            _, ready, _ = select.select([], [self._master], [], 0.05)
            if ready:
                frame = frame[os.write(self._master, frame):]


def _parse_rows(text: str, width: int, what: str) -> list[tuple[float, ...]]:
    out = []
    for part in filter(None, (p.strip() for p in text.split(";"))):
        try:
            row = tuple(float(v) for v in part.split(","))
        except ValueError:
            row = ()
        if len(row) != width or not all(map(math.isfinite, row)):
            raise ValueError(f"bad {what} {part!r}: expected {width} comma-separated numbers")
        out.append(row)
    return out


def parse_obstacles(text: str) -> list[tuple[float, float, float]]:
    """``"x,y,r;x,y,r"`` (cm) -> list of circles. ValueError names a malformed entry."""
    return _parse_rows(text, 3, "obstacle (x,y,r)")


def parse_walls(text: str) -> list[tuple[float, float, float, float, float]]:
    """``"x1,y1,x2,y2,t;..."`` (cm) -> list of walls. ValueError names a malformed entry."""
    out = _parse_rows(text, 5, "wall (x1,y1,x2,y2,thickness)")
    for row in out:
        if row[4] < 0:
            raise ValueError(f"bad wall {','.join(f'{v:g}' for v in row)!r}: thickness < 0")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m firmware_bridge.emulator",
                                 description="Maxelbot motor board + OAM emulator on a pty")
    ap.add_argument("--obstacles", default="", help='circles "x,y,r;x,y,r" in cm')
    ap.add_argument("--walls", default="",
                    help='capsule walls "x1,y1,x2,y2,thickness;..." in cm')
    ap.add_argument("--pose", default="0,0,0", help="start x,y (cm), heading (rad)")
    ap.add_argument("--noise", type=float, default=0.0, help="raw-reading noise std, counts")
    ap.add_argument("--watchdog-ms", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--print-every", type=float, default=0.0, help="print the pose every S s")
    args = ap.parse_args(argv)
    try:
        obstacles, walls = parse_obstacles(args.obstacles), parse_walls(args.walls)
    except ValueError as e:
        ap.error(str(e))
    try:
        pose = tuple(float(v) for v in args.pose.split(","))
        if len(pose) != 3:
            raise ValueError
    except ValueError:
        ap.error(f"bad --pose {args.pose!r}: expected x,y,heading")
    emu = Emulator(obstacles, pose, args.noise, args.watchdog_ms, realtime=True,
                   seed=args.seed, walls=walls)
    print(emu.start(), flush=True)
    try:
        while True:
            time.sleep(args.print_every or 1.0)
            if args.print_every:
                x, y, th = emu.pose
                print(f"t={emu.t:.1f}s x={x:.1f}cm y={y:.1f}cm heading={th:.3f}rad "
                      f"powers={emu.powers}", flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        emu.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
