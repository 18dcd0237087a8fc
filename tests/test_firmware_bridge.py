"""Maxelbot bridge: GP2D12 model, AP-lite (Figs 8.5/8.6), protocol, and the emulator on a pty."""

from __future__ import annotations

import math
import os
import random
import sys
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from firmware_bridge import aplite, gp2d12, protocol
from firmware_bridge.aplite import APLite, APLiteParams, aplite_step, velocity_to_powers
from firmware_bridge.boards import BoardTimeout, Link, MotorBoard, ObstacleModule, connect
from firmware_bridge.emulator import Emulator, parse_obstacles, ray_distances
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
    build_frame,
    encode,
)
from firmware_bridge.transport import TransportError, open_transport, parse_url
from tests.integration.harness import wait_until

# raw 300 -> (6787/297 - 4)/2.54 = (22.852 - 4)/2.54 = 7.422 in; r = 30 - 7.422 = 22.578 in
RAW_NEAR, R_NEAR = 300, 30.0 - (6787.0 / 297.0 - 4.0) / 2.54


# --- GP2D12 ------------------------------------------------------------------------
def test_gp2d12_hand_worked_values():
    # raw 100: 6787/97 = 69.969; -4 = 65.969 cm; /2.54 = 25.972 in
    assert gp2d12.raw_to_inches(100) == pytest.approx(25.972, abs=1e-3)
    # raw 550 (closest): 6787/547 - 4 = 8.408 cm = 3.310 in
    assert gp2d12.raw_to_inches(550) == pytest.approx(3.310, abs=1e-3)
    assert gp2d12.raw_to_cm(100) == pytest.approx(65.969, abs=1e-3)
    # readings <= 30 are ignored: nothing seen (inf), vectorised
    out = gp2d12.raw_to_inches(np.array([0, 30, 31]))
    assert np.isinf(out[:2]).all() and np.isfinite(out[2])
    assert list(gp2d12.valid([0, 30, 31, 500])) == [False, False, True, True]


def test_gp2d12_inverse_and_range():
    # 80 cm: 6787/84 + 3 = 83.8 -> 84; 10 cm: 6787/14 + 3 = 487.8 -> 488
    assert list(gp2d12.distance_to_raw([80.0, 10.0, 5.0, 80.5, np.inf])) == [84, 488, 488, 0, 0]
    cm = np.linspace(10, 80, 50)
    back = gp2d12.raw_to_cm(gp2d12.distance_to_raw(cm))
    assert np.all(np.abs(back - cm) < 0.02 * cm + 0.2)  # A/D rounding only
    assert gp2d12.inches_to_raw(10.0) == gp2d12.distance_to_raw(25.4)


# --- AP-lite -----------------------------------------------------------------------
def test_aplite_no_obstacle_straight_at_maxspeed():
    # v = 70 -> vx = FR*v = 35; Fx = 100 -> vx = 135, vy = 0; w = turn(atan2(0, 100)) = 0;
    # powers int(135 +- 0) = 135 both -> capped: left = 70*135/135 = 70, right = 70.
    left, right, s = aplite_step([0, 0, 0, 0])
    assert (left, right) == (70, 70) and s.current_velocity == pytest.approx(135.0)
    # next call: vx = 67.5 + 100 = 167.5: still (70, 70); readings <= 30 change nothing
    left, right, s = aplite_step([30, 12, 0, 30], s)
    assert (left, right) == (70, 70) and s.fx == 100.0 and s.fy == 0.0


def test_aplite_obstacle_dead_ahead_stops():
    # S1, S2 read 300: F = 5 * 22.578 = 112.89 each; Fx = 100 - 2*112.89*cos 20° = -112.16;
    # Fy = 0 (symmetric). vx = 35 - 112.16 < 0 -> theta_new = pi: outside [-pi/2, pi/2]: stop.
    left, right, s = aplite_step([0, RAW_NEAR, RAW_NEAR, 0])
    assert (left, right) == (0, 0) and s.stopped
    assert s.fx == pytest.approx(100 - 2 * 5 * R_NEAR * math.cos(math.radians(20)))
    assert s.fy == pytest.approx(0.0, abs=1e-12)


def test_aplite_obstacle_on_right_turns_left():
    # S0 (-60°) reads 300: F = 4 * 22.578 = 90.31; Fx = 100 - 90.31*cos(-60°) = 54.84,
    # Fy = -90.31*sin(-60°) = +78.21 (pushed left). vx = 35 + 54.84 = 89.84, vy = 78.21,
    # v = 119.12; w = atan2(78.21, 54.84) = 0.959 rad. right = int(119.12*1.959) = 233,
    # left = int(119.12*0.041) = 4 -> cap: left = 70*4/233 = 1 (C int division), right = 70.
    left, right, s = aplite_step([RAW_NEAR, 0, 0, 0])
    assert (left, right) == (1, 70)
    assert s.w == pytest.approx(math.atan2(78.21, 54.84), abs=1e-3)
    # mirror image: obstacle on the left (S3) -> right motor slows, robot turns right
    assert aplite_step([0, 0, 0, RAW_NEAR])[:2] == (70, 1)


def test_aplite_momentum_and_strict_stop():
    # Cruising (v = 200: the fixed point of v = 0.5 v + 100), a weak frontal push
    # Fx = 100 - 2*5*r*cos20 slightly negative: Fig 8.5 keeps going until FR*v + Fx < 0.
    raw = int(gp2d12.inches_to_raw(19.0))  # both middle sensors at ~19 in: Fx ~ -4
    cruise = aplite.APLiteState(current_velocity=200.0)
    left, right, s = aplite_step([0, raw, raw, 0], cruise)
    assert s.fx < 0 and (left, right) == (70, 70)
    stops = 1
    while not s.stopped and stops < 20:
        _, _, s = aplite_step([0, raw, raw, 0], s)
        stops += 1
    assert s.stopped and stops < 12
    strict = APLiteParams(stop_when_fx_negative=True)
    assert aplite_step([0, raw, raw, 0], cruise, strict)[:2] == (0, 0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 550), min_size=4, max_size=4),
       st.floats(0.0, 300.0, allow_nan=False))
def test_aplite_properties(raw, v):
    state = aplite.APLiteState(current_velocity=v)
    left, right, s = aplite_step(raw, state)
    assert 0 <= left <= 70 and 0 <= right <= 70
    # mirror symmetry: swapping S0<->S3 and S1<->S2 swaps the motors
    assert aplite_step(raw[::-1], state)[:2] == (right, left)
    # a single side sensor never stops the robot (Fx >= 100 - 4*30*cos 60° = 40)
    assert not aplite_step([raw[0], 0, 0, 0], state)[2].stopped


def test_aplite_class_and_turn_function():
    ap = APLite()
    assert ap.step([0, 0, 0, 0]) == (70, 70) and ap.state.current_velocity == 135.0
    ap.reset()
    assert ap.state.current_velocity == 70.0
    assert aplite.turn_function(math.radians(150)) == pytest.approx(math.radians(30))
    assert aplite.turn_function(math.radians(-150)) == pytest.approx(math.radians(-30))
    assert aplite.turn_function(-math.pi) == aplite.turn_function(math.pi) == 0.0


def test_velocity_to_powers():
    assert velocity_to_powers(50, 0.0) == (50, 50)
    assert velocity_to_powers(100, 0.0) == (70, 70)  # capped at MAXSPEED
    # w = 0.5: right = 50 + 25 = 75, left = 25 -> cap: left = 70*25/75 = 23, right = 70
    assert velocity_to_powers(50, 0.5) == (23, 70)
    assert velocity_to_powers(-5, 0.3) == (0, 0) and velocity_to_powers(float("nan"), 0) == (0, 0)
    assert aplite.command_to_powers(-1.0, 2.0, 10.0) == (0, 0)  # backward: stop
    assert aplite.command_to_powers(5.0, 0.0, 10.0) == (50, 50)


# --- protocol ----------------------------------------------------------------------
U8, SEQ = st.integers(0, 255), st.integers(0, 255)
POWER, I32 = st.integers(0, 100), st.integers(-2**31, 2**31 - 1)
MESSAGES = st.one_of(
    st.builds(SetPower, POWER, POWER, seq=SEQ),
    st.builds(Stop, seq=SEQ), st.builds(GetOdometry, seq=SEQ),
    st.builds(ReadIR, seq=SEQ), st.builds(Ping, seq=SEQ),
    st.builds(Ack, U8, POWER, POWER, seq=SEQ),
    st.builds(Odometry, U8, POWER, POWER, I32, I32, I32, I32,
              st.integers(-protocol.HEADING_MAX, protocol.HEADING_MAX), seq=SEQ),
    st.builds(IRReadings, st.tuples(*[st.integers(0, 1023)] * 4), seq=SEQ),
    st.builds(Pong, U8, st.integers(0, 65535), seq=SEQ),
)


def test_crc16_check_value():
    assert protocol.crc16(b"123456789") == 0x29B1


@settings(max_examples=200, deadline=None)
@given(st.lists(MESSAGES, min_size=1, max_size=5), st.integers(1, 7))
def test_protocol_round_trip_every_type(msgs, chunk):
    stream = b"".join(encode(m) for m in msgs)
    dec, out = Decoder(), []
    for i in range(0, len(stream), chunk):  # arbitrary read boundaries
        out += dec.feed(stream[i:i + chunk])
    assert out == msgs and not dec.errors and dec.pending == 0


@settings(max_examples=100, deadline=None)
@given(st.binary(max_size=80).map(lambda b: b.replace(b"\xa5", b"")), MESSAGES)
def test_garbage_before_valid_frame(garbage, msg):
    dec = Decoder()
    assert dec.feed(garbage + encode(msg)) == [msg]
    assert dec.errors["garbage"] == len(garbage)


def test_garbage_with_start_bytes_resyncs():
    rng = random.Random(7)
    msg = IRReadings((1, 2, 3, 4), seq=9)
    for _ in range(50):
        junk = bytes(rng.choice([0xA5, 0x01, rng.randrange(256)]) for _ in range(40))
        dec = Decoder()
        assert dec.feed(junk + encode(msg)) == [msg]
        assert sum(dec.errors.values()) > 0


def test_corrupted_frames_are_counted_not_raised():
    good = encode(SetPower(40, 60, seq=3))
    dec = Decoder()
    bad_crc = good[:-1] + bytes([good[-1] ^ 0xFF])
    assert dec.feed(bad_crc) == [] and dec.errors["bad_crc"] == 1
    assert dec.feed(good) == [SetPower(40, 60, seq=3)]  # recovers at once
    # truncated frame, then silence: flush drops it; a truncated frame then a good one
    dec = Decoder()
    assert dec.feed(good[:6]) == [] and dec.pending == 6
    dec.flush()
    assert dec.errors["truncated"] == 1 and dec.pending == 0
    assert dec.feed(good[:6] + good) == [SetPower(40, 60, seq=3)]
    # out-of-range power (crc valid), wrong version, unknown type, wrong length, huge length
    dec = Decoder()
    frames = [build_frame(0x01, 1, bytes([101, 0])), build_frame(0x01, 1, bytes([1, 2]), 2),
              build_frame(0x42, 1, b""), build_frame(0x01, 1, bytes([1])),
              bytes([0xA5, 1, 1, 1, 200])]
    assert dec.feed(b"".join(frames) + good) == [SetPower(40, 60, seq=3)]
    for reason in ("out_of_range", "bad_version", "unknown_type"):
        assert dec.errors[reason] == 1, reason
    assert dec.errors["bad_length"] == 2
    with pytest.raises(ValueError):
        encode(SetPower(101, 0))  # the sender's bug is an exception, not a bad frame
    assert Decoder().feed(encode(IRReadings((0, 0, 0, 1024)), validate=False)) == []


# --- transport ---------------------------------------------------------------------
def test_transport_urls(monkeypatch):
    assert parse_url("serial:/dev/ttyUSB0?baud=115200") == (
        "serial", "/dev/ttyUSB0", {"baud": "115200"})
    assert parse_url("i2c:/dev/i2c-1?motor=0x10&oam=0x20")[2] == {"motor": "0x10", "oam": "0x20"}
    with pytest.raises(ValueError):
        parse_url("tcp://host:1")
    monkeypatch.setitem(sys.modules, "smbus2", None)  # import smbus2 -> ImportError
    with pytest.raises(TransportError, match="hw"):
        open_transport("i2c:/dev/i2c-1?motor=0x10&oam=0x20")
    with pytest.raises(TransportError):
        open_transport("serial:/dev/does-not-exist-42")


class _Msg(list):
    """``[kind, addr, data-or-length, read buffer]``; iterating gives the bytes read."""

    def __iter__(self):
        return iter(self[3])


class _FakeSMBus2:
    """smbus2 stand-in (module, i2c_msg and SMBus in one): each address one board."""

    def __init__(self, emu):
        self.emu, self.pending, self.decoders = emu, {}, {}
        self.i2c_msg = self
        self.SMBus = lambda path: self

    @staticmethod
    def write(addr, data):
        return _Msg(["w", addr, bytes(data), []])

    @staticmethod
    def read(addr, n):
        return _Msg(["r", addr, n, []])

    def i2c_rdwr(self, msg):
        if msg[0] == "w":  # a board decodes its request and prepares the reply
            for m in self.decoders.setdefault(msg[1], Decoder()).feed(msg[2]):
                self.pending[msg[1]] = encode(self.emu.handle(m))
            return
        frame = self.pending.pop(msg[1], b"")[:msg[2]]
        msg[3][:] = frame + bytes(msg[2] - len(frame))  # padded with 0x00

    def close(self):
        pass


def test_i2c_transport_with_fake_bus(monkeypatch):
    emu = Emulator([(50.0, 0.0, 30.0)])
    fake = _FakeSMBus2(emu)
    monkeypatch.setitem(sys.modules, "smbus2", fake)
    t = open_transport("i2c:/dev/i2c-1?motor=0x10&oam=0x20")
    motor, oam = MotorBoard(t, timeout=0.05), ObstacleModule(t, timeout=0.05)
    assert motor.set_power(20, 30).right == 30 and emu.powers == (20, 30)
    assert oam.read_ir()[1] > 300
    assert set(fake.decoders) == {0x10, 0x20}  # each board got its own requests
    t.close()


def test_silent_board_times_out():
    master, slave = os.openpty()  # nobody answers
    try:
        t = open_transport("pty:" + os.ttyname(slave))
        start = time.monotonic()
        with pytest.raises(BoardTimeout):
            MotorBoard(t, timeout=0.05, retries=1).odometry()
        assert time.monotonic() - start < 1.0
        assert Link.of(t).stats["retries"] == 1
        t.close()
    finally:
        os.close(master)
        os.close(slave)


# --- emulator over a real pty ------------------------------------------------------
@pytest.fixture
def rig():
    """A deterministic emulator with a wall ahead, and connected clients."""
    emu = Emulator([(50.0, 0.0, 30.0)], watchdog_ms=500)
    path = emu.start()
    transport, motor, oam = connect("pty:" + path, timeout=0.5, retries=2)
    yield emu, motor, oam
    transport.close()
    emu.stop()
    assert emu._thread is None


def test_emulator_set_power_moves_forward(rig):
    emu, motor, _ = rig
    assert motor.ping().board == protocol.BOARD_BOTH
    ack = motor.set_power(50, 50)
    assert (ack.left, ack.right) == (50, 50) == emu.powers
    emu.advance(0.4)  # 50 % of 50 cm/s for 0.4 s = 10 cm
    x, y, th = emu.pose
    assert x == pytest.approx(10.0, abs=1e-6) and y == pytest.approx(0.0, abs=1e-9)
    odo = motor.odometry()
    assert odo.pose_valid and odo.x_cm == pytest.approx(10.0, abs=0.1)
    assert odo.left_ticks == odo.right_ticks == pytest.approx(100, abs=1)  # 10 ticks/cm
    motor.set_power(0, 40)  # right wheel only: turns left (counter-clockwise)
    emu.advance(0.2)
    assert emu.pose[2] > 0
    motor.stop()
    assert emu.powers == (0, 0)


def test_emulator_obstacle_in_front_reads_high_on_middle_sensors(rig):
    _, _, oam = rig
    raw = oam.read_ir()
    assert raw.shape == (4,) and raw.dtype == np.int64
    assert raw[1] > 300 and raw[2] > 300 and raw[0] == raw[3] == 0  # wall ~12 cm ahead
    left, right = APLite().step(raw)
    assert (left, right) == (0, 0)  # AP-lite stops in front of it


def test_emulator_watchdog_deterministic(rig):
    emu, motor, _ = rig
    motor.set_power(60, 60)
    emu.advance(0.45)
    assert emu.powers == (60, 60)
    motor.set_power(60, 60)  # refresh: the clock restarts
    emu.advance(0.45)
    assert emu.powers == (60, 60)
    emu.advance(0.1)  # > 500 ms since the last command
    assert emu.powers == (0, 0)
    odo = motor.odometry()
    assert odo.watchdog_tripped and (odo.left, odo.right) == (0, 0)


def test_emulator_watchdog_realtime():
    with Emulator(watchdog_ms=100, realtime=True) as emu:
        transport, motor, _ = connect("pty:" + emu.pty_path, timeout=0.5)
        try:
            motor.set_power(30, 30)
            wait_until(lambda: emu.powers == (0, 0), 2.0, "the watchdog", poll=0.01)
            assert emu.pose[0] > 0
            assert motor.odometry().watchdog_tripped
        finally:
            transport.close()


def test_emulator_noise_and_geometry():
    emu = Emulator([(60.0, 0.0, 40.0)], noise=5.0, seed=1)
    raws = np.array([emu.read_raw() for _ in range(50)])
    assert raws.min() >= 0 and raws.max() <= gp2d12.RAW_MAX
    assert raws[:, 1].std() > 1 and (raws[:, 0] <= 30).all()  # noise alone stays filtered
    d = ray_distances(np.zeros((1, 2)), np.array([[1.0, 0.0]]), np.array([[10.0, 0, 2.0]]))
    assert d[0] == pytest.approx(8.0)
    assert parse_obstacles("60,0,10; 1,2,3") == [(60.0, 0.0, 10.0), (1.0, 2.0, 3.0)]


def test_obstacle_module_shares_link_with_motor_board(rig):
    _, motor, oam = rig
    assert isinstance(oam, ObstacleModule) and motor.link is oam.link
    for _ in range(5):
        motor.set_power(10, 10)
        assert oam.read_ir()[1] > 0
    assert motor.link.stats["stale"] == 0 and not motor.link.decoder.errors
