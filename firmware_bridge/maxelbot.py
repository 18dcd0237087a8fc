"""MaxelbotBody: the agent process's body on a real (or emulated) Maxelbot.

The mind is unchanged: it gets a perception and returns a velocity command. This body

- adds what the four GP2D12 sensors see to the world's perception (each reading
  within range becomes a sensed obstacle point of radius ``ir_radius`` along that
  sensor's virtual angle), so the robot also avoids what the world does not know;
- turns the mind's world-frame velocity into the robot frame with the odometry
  heading and into motor powers through AP-lite's mapping
  (``firmware_bridge.aplite.command_to_powers``; a backward command pivots in place:
  the Maxelbot only drives forward);
- reports its measured pose: odometry displacement since the body started, in world
  units (the world anchors it at the robot's position when the body joined);
- stops the motors on every way out: ``stop()``, ``close()``, a lost link (any board
  error), process exit (atexit) and SIGTERM/SIGINT (the agent's handlers call stop).
  The motor board's own watchdog (0.5 s without a command) is the last line.

Units: the world's units are centimetres unless ``units_per_cm`` says otherwise; a
hardware run is real time, so ``power_per_unit`` (% power per world unit per tick)
depends on the world's ``--rate`` (default 20: 10 ticks/s, 1 unit = 1 cm, 50 cm/s at
full power). The robot's heading at start is the world's +x axis.
"""

from __future__ import annotations

import atexit
import logging
import math
from urllib.parse import parse_qs, urlsplit

import numpy as np

from agents.body import Body
from agents.perception import Perception
from firmware_bridge import gp2d12
from firmware_bridge.aplite import SENSOR_ANGLES_RAD, command_to_powers
from firmware_bridge.boards import BoardError, BoardTimeout, connect
from firmware_bridge.transport import TransportError

log = logging.getLogger("daedalus.maxelbot")
LINK_ERRORS = (BoardError, BoardTimeout, TransportError, OSError, ValueError)


class MaxelbotBody(Body):
    kind = "maxelbot"
    external_pose = True

    def __init__(self, url: str, *, units_per_cm: float = 1.0, power_per_unit: float = 20.0,
                 ir_radius: float = 2.0, timeout: float = 0.1, retries: int = 2):
        self.url = url
        self.scale = float(units_per_cm)
        self.ppu = float(power_per_unit)
        self.ir_radius = float(ir_radius)
        self.transport, self.motor, self.oam = connect(url, timeout=timeout, retries=retries)
        self.faults = 0
        self._closed = False
        self.stopped = True
        self._heading = 0.0
        self._last = (np.zeros(2), np.zeros(2))
        atexit.register(self.stop)
        self._read_odometry()

    # ------------------------------------------------------------------ sensing
    def _read_odometry(self):
        if getattr(self, "_closed", False):
            return None
        try:
            od = self.motor.odometry()
        except LINK_ERRORS as exc:
            self._fault("odometry", exc)
            return None
        self._heading = od.heading_rad
        pos = np.array([od.x_cm, od.y_cm]) * self.scale
        return pos

    def sense(self, perception: Perception) -> Perception:
        """The world's perception (N = 1) plus the obstacles the IR sensors see."""
        try:
            raw = self.oam.read_ir()
        except LINK_ERRORS as exc:
            self._fault("IR", exc)
            return perception
        inches = gp2d12.raw_to_inches(np.asarray(raw, np.float64))
        seen = np.isfinite(inches) & (np.asarray(raw) > gp2d12.IGNORE_AT_OR_BELOW)
        if not seen.any() or perception.dim != 2:
            return perception
        d = inches[seen] * 2.54 * self.scale  # world units
        ang = self._heading + np.asarray(SENSOR_ANGLES_RAD)[seen]
        rel = np.stack([d * np.cos(ang), d * np.sin(ang)], axis=1)
        o_rel = np.concatenate([perception.obstacle_rel[0][perception.obstacle_radius[0] > 0],
                                rel])
        o_rad = np.concatenate([perception.obstacle_radius[0][perception.obstacle_radius[0] > 0],
                                np.full(len(rel), self.ir_radius)])
        return Perception(**{**perception.__dict__, "obstacle_rel": o_rel[None],
                             "obstacle_radius": o_rad[None]})

    # ------------------------------------------------------------------ acting
    def act(self, command: np.ndarray) -> None:
        """World-frame velocity ``(2,)`` in units/tick -> robot frame -> motor powers."""
        if self._closed:
            return
        c = np.asarray(command, np.float64)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            self.stop()  # a malformed command never reaches the motors
            return
        h = self._heading
        vx = math.cos(h) * c[0] + math.sin(h) * c[1]
        vy = -math.sin(h) * c[0] + math.cos(h) * c[1]
        left, right = command_to_powers(max(vx, 0.0), vy, self.ppu)
        try:
            self.motor.set_power(left, right)
            self.stopped = left == 0 and right == 0
        except LINK_ERRORS as exc:
            self._fault("set power", exc)
            self.stop()

    def stop(self) -> None:
        """Motors off now; safe any time, any number of times, even with the link down."""
        self.stopped = True
        if self._closed:
            return  # stopped when closed; the link is gone
        try:
            self.motor.stop()
        except LINK_ERRORS as exc:  # the board's watchdog stops the motors anyway
            log.warning("maxelbot: stop not acknowledged (%s); the board watchdog will", exc)

    def pose(self):
        """``(position (2,), velocity (2,))`` in world units (and per tick) from odometry."""
        pos = self._read_odometry()
        if pos is None:
            return None
        vel = pos - self._last[0]
        self._last = (pos, vel)
        return pos, vel

    def _fault(self, what: str, exc: Exception) -> None:
        self.faults += 1
        log.warning("maxelbot: %s failed (%s)", what, exc)

    def close(self) -> None:
        if self._closed:
            return
        self.stop()
        self._closed = True
        try:
            self.transport.close()
        except OSError:
            pass
        atexit.unregister(self.stop)


def open_body(port: str) -> MaxelbotBody:
    """The body for ``daedalus agent --body maxelbot --port URL``.

    URL: a transport URL (``serial:/dev/ttyUSB0``, ``pty:/dev/pts/3``,
    ``i2c:/dev/i2c-1?motor=0x10&oam=0x20``) with optional body settings in the query:
    ``scale`` (world units per cm), ``ppu`` (% power per unit/tick), ``ir_radius``.
    """
    parts = urlsplit(port)
    q = parse_qs(parts.query)
    body_keys = {"scale": "units_per_cm", "ppu": "power_per_unit", "ir_radius": "ir_radius"}
    kw = {}
    for key, name in body_keys.items():
        if key in q:
            try:
                kw[name] = float(q[key][-1])
            except ValueError:
                raise ValueError(f"{port}: {key} must be a number") from None
    rest = "&".join(f"{k}={v[-1]}" for k, v in q.items() if k not in body_keys)
    url = f"{parts.scheme}:{parts.path}" + (f"?{rest}" if rest else "")
    return MaxelbotBody(url, **kw)
