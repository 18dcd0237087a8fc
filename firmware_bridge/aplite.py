"""AP-lite: the Maxelbot's physics-based obstacle avoidance (thesis §8.4.1, Figs 8.5, 8.6).

A constant attractive goal force ``(Fx, Fy) = (100, 0)`` pulls the robot forward; each
of the four front IR sensors S0 (right) .. S3 (left) that sees an obstacle closer than
``RANGE = 30`` inches pushes back with Hooke's law ``F = k * r``, ``r = RANGE - d``
(``kmid = 5`` for S1, S2; ``kside = 4`` for S0, S3), along its virtual angle. The net
force changes the velocity (``STEP = mass = 1``, friction ``FR = 0.5``), and the
velocity's change of direction sets the turn ``w``; motor powers are
``v +/- v * alpha * w`` (right +, left -), capped proportionally at ``MAXSPEED = 70``
(% power). Motion is forward only: the robot stops when the velocity points backwards
(the net force won), and a motor whose power comes out negative is off.

Robot frame: x forward, y to the LEFT, angles in radians, positive = counter-clockwise
(to the left). A positive ``w`` makes the right motor faster: the robot turns left.

Decision: the sensors' virtual angles (Fig 8.7 is only a picture)
-----------------------------------------------------------------
``S0 = -60°, S1 = -20°, S2 = +20°, S3 = +60°`` (:data:`SENSOR_ANGLES_DEG`). Why:

- symmetric pairs: an obstacle dead ahead seen equally by S1 and S2 gives ``Fy = 0``,
  so the robot stops straight instead of veering (the text: "if both sensors in the
  middle ... are reading high values ... the robot comes to a halt");
- the middle pair near the heading can beat the goal force: ``2 * 5 * r * cos 20° > 100``
  for ``r > 10.6`` in, i.e. both middle sensors closer than 19.4 in stop the robot; with
  all four sensors on a wall (``r * (10 cos 20° + 8 cos 60°) > 100``) it stops at 22.5 in
  ("these sensor angles allow us to effectively model the robot's stopping behavior
  when all sensors detect an obstacle in front");
- the side sensors at 60° mostly push sideways: one side sensor alone can never stop
  the robot (``Fx >= 100 - 4 * 30 * cos 60° = 40 > 0``) but turns it hard
  (``Fy = 4 r sin 60°``), as in Figs 8.12, 8.13 (a right-side reading cuts the LEFT
  motor's power to 0 while the right motor runs).

Other readings of the pseudocode (each marked ``# decision`` below): the powers are 0
when the velocity leaves the first/fourth quadrant (Fig 8.5 leaves them unassigned);
``atan2``'s -pi is treated as +pi (Fig 8.6's intervals leave -pi out); C's ``(int)`` cast
and integer division truncate toward zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from firmware_bridge.gp2d12 import IGNORE_AT_OR_BELOW, raw_to_inches

SENSOR_ANGLES_DEG = (-60.0, -20.0, 20.0, 60.0)  # S0 (right) .. S3 (left); + = left
SENSOR_ANGLES_RAD = tuple(math.radians(a) for a in SENSOR_ANGLES_DEG)
MIDDLE_SENSORS = (1, 2)  # S1, S2 use kmid; S0, S3 use kside


@dataclass(frozen=True)
class APLiteParams:
    """The constants of Fig 8.5 (units in comments)."""

    range_in: float = 30.0  # RANGE: reactive distance to an obstacle, inches
    maxspeed: int = 70  # MAXSPEED: maximum power to the motors, % power
    step: float = 1.0  # STEP: step size
    mass: float = 1.0  # mass of the robot
    kmid: float = 5.0  # Hooke's constant, two middle sensors (S1, S2)
    kside: float = 4.0  # Hooke's constant, two outside sensors (S0, S3)
    fr: float = 0.5  # FR: friction
    alpha: float = 1.0  # alpha: decides the amount to turn
    goal_fx: float = 100.0  # Fx: attractive goal force in x (forward)
    goal_fy: float = 0.0  # Fy: the robot does not move sideways
    initial_velocity: float = 70.0  # current_velocity's initial value, % power
    angles: tuple = SENSOR_ANGLES_RAD  # virtual sensor angles S0..S3, rad
    # Fig 8.5 stops only once vx = FR*v + Fx < 0, a few calls after Fx < 0 when the
    # robot was cruising (v carries momentum). True stops on the first call with Fx < 0.
    stop_when_fx_negative: bool = False


DEFAULT = APLiteParams()


@dataclass(frozen=True)
class APLiteState:
    """What AP-lite carries between calls, plus the last call's forces (diagnostics).

    current_velocity: ``v`` of Fig 8.5, % power. fx, fy: net force of the last call.
    w: last turn angle, rad. stopped: the last call stopped the robot.
    """

    current_velocity: float = DEFAULT.initial_velocity
    fx: float = 0.0
    fy: float = 0.0
    w: float = 0.0
    stopped: bool = False


def turn_function(angle: float) -> float:
    """Fig 8.6: the turn (rad) for a velocity change pointing at ``angle`` (rad)."""
    if angle == -math.pi:  # decision: atan2's -pi is the same direction as +pi
        angle = math.pi
    angle_radians = angle
    if math.pi / 2.0 < angle <= math.pi:  # robot moving to the second quadrant
        angle_radians = math.pi - angle
    if -math.pi < angle < -math.pi / 2.0:  # third quadrant (only used in backward move)
        angle_radians = -math.pi - angle
    return angle_radians


def _cdiv(a: int, b: int) -> int:
    """C integer division (truncates toward zero)."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b > 0) else -q


def motor_powers(v: float, w: float, alpha: float = 1.0, maxspeed: int = 70) -> tuple[int, int]:
    """Fig 8.5's power mapping: ``(left, right)`` % power for speed ``v`` and turn ``w`` (rad).

    ``power_right = v + v*alpha*w``, ``power_left = v - v*alpha*w``, capped
    proportionally at ``maxspeed``; a negative power is 0 (the motor is not driven).
    """
    power_right = int(v + v * alpha * w)  # (int) cast truncates toward zero
    power_left = int(v - v * alpha * w)
    # proportionally cap the motor power
    if power_right > maxspeed or power_left > maxspeed:  # "dcl" is power_left
        if power_right >= power_left:
            power_left = _cdiv(maxspeed * power_left, power_right)
            power_right = maxspeed
        else:
            power_right = _cdiv(maxspeed * power_right, power_left)
            power_left = maxspeed
    # "if (dcr >= 0) moveforward right motor": a negative power leaves the motor off
    return max(power_left, 0), max(power_right, 0)


def aplite_step(raw, state: APLiteState | None = None, params: APLiteParams = DEFAULT):
    """One call of Fig 8.5 on four raw GP2D12 readings ``raw`` (S0..S3, A/D counts).

    Returns ``(left_power, right_power, new_state)``, powers in % (ints 0..maxspeed).
    """
    p = params
    state = state if state is not None else APLiteState(current_velocity=p.initial_velocity)
    raw = np.asarray(raw, dtype=np.float64).reshape(4)
    v = state.current_velocity  # v = current_velocity
    vx = p.fr * v  # vx = FR * v: velocity drops with friction
    vy = 0.0  # vy = 0: no sideways velocity
    fx, fy = p.goal_fx, p.goal_fy  # Fx = 100.0, Fy = 0.0
    for i in range(4):  # for (all four sensors)
        if raw[i] > IGNORE_AT_OR_BELOW:  # if (sensor_reading > 30)
            r = p.range_in - float(raw_to_inches(raw[i]))  # r = RANGE - inches
            if r < 0:  # if (r < 0) r = 0: no obstacle seen
                r = 0.0
            theta = p.angles[i]  # theta = virtual_sensor_angle_in_radians
            k = p.kmid if i in MIDDLE_SENSORS else p.kside
            F = k * r  # F = kmid * r  or  F = kside * r
            fx = fx - F * math.cos(theta)  # Fx = Fx - (F * cos(theta)): repulsive x
            fy = fy - F * math.sin(theta)  # Fy = Fy - (F * sin(theta)): repulsive y
    delta_vx = p.step * fx / p.mass  # delta_vx = STEP * Fx / mass
    delta_vy = p.step * fy / p.mass  # delta_vy = STEP * Fy / mass
    vx = vx + delta_vx  # vx = vx + delta_vx
    vy = vy + delta_vy  # vy = vy + delta_vy
    v = math.sqrt(vx * vx + vy * vy)  # v = sqrt(vx*vx + vy*vy)
    delta = math.atan2(delta_vy, delta_vx)  # direction of change in velocity
    w = turn_function(delta)  # w = turn_function(delta)
    theta_new = math.atan2(vy, vx)  # robot moves in first or fourth quadrant
    moving = -math.pi / 2.0 <= theta_new <= math.pi / 2.0
    if p.stop_when_fx_negative and fx < 0:
        moving = False
    if moving:
        left, right = motor_powers(v, w, p.alpha, p.maxspeed)
    else:  # decision: Fig 8.5 assigns no power here; the robot stops
        left, right = 0, 0
    new = replace(state, current_velocity=v, fx=fx, fy=fy, w=w, stopped=not moving)
    return left, right, new  # current_velocity = v


def velocity_to_powers(v_forward: float, omega: float, alpha: float = 1.0,
                       maxspeed: int = 70) -> tuple[int, int]:
    """A mind's command through AP-lite's power mapping: ``(left, right)`` % power.

    v_forward: speed along the heading, % power (<= 0 or NaN: stop, forward only).
    omega: the turn, rad, positive = left: the direction of the commanded velocity
    relative to the heading (AP-lite's ``w``), clipped to [-pi/2, pi/2].
    """
    if not v_forward > 0:  # also catches NaN
        return 0, 0
    w = min(max(float(omega), -math.pi / 2.0), math.pi / 2.0)
    return motor_powers(float(v_forward), w, alpha, maxspeed)


def command_to_powers(vx: float, vy: float, power_per_unit: float, alpha: float = 1.0,
                      maxspeed: int = 70) -> tuple[int, int]:
    """A 2D velocity in the robot frame (x forward, y left) to ``(left, right)`` % power.

    Speed ``hypot(vx, vy) * power_per_unit`` (% power per velocity unit), turn
    ``atan2(vy, vx)``; a backward component (``vx < 0``) stops the robot.
    """
    if not vx >= 0:
        return 0, 0
    return velocity_to_powers(math.hypot(vx, vy) * power_per_unit, math.atan2(vy, vx),
                              alpha, maxspeed)


class APLite:
    """AP-lite with its state: ``step(raw) -> (left, right)`` % power."""

    def __init__(self, params: APLiteParams = DEFAULT):
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Back to the initial velocity (70 % power), as when the robot starts."""
        self.state = APLiteState(current_velocity=self.params.initial_velocity)

    def step(self, raw) -> tuple[int, int]:
        """Powers ``(left, right)`` in % for four raw readings S0..S3."""
        left, right, self.state = aplite_step(raw, self.state, self.params)
        return left, right
