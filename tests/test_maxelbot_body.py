"""The Maxelbot body over the board emulator (a real pty, the real pyserial path)."""

from __future__ import annotations

import numpy as np
import pytest

from agents.body import SimBody
from agents.conformance import body_api_test, non_finite_commands, sample_perception
from firmware_bridge.emulator import Emulator
from firmware_bridge.maxelbot import MaxelbotBody, open_body


@pytest.fixture
def emulator():
    emu = Emulator(obstacles=[(50.0, 0.0, 20.0)], pose=(0.0, 0.0, 0.0))
    path = emu.start()
    yield emu, path
    emu.stop()


def test_both_bodies_pass_the_conformance_test(emulator):
    emu, path = emulator
    body_api_test(SimBody)
    body_api_test(lambda: open_body(f"pty:{path}"), advance=emu.advance)


def test_sim_body_keeps_no_trace_of_a_refused_command():
    body = SimBody()
    for bad in non_finite_commands(2):
        body.act(np.array([2.0, 0.5]))
        assert body.last_command == (2.0, 0.5) and not body.stopped
        body.act(bad)
        assert body.last_command is None and body.stopped, bad


def test_ir_obstacle_is_added_to_the_perception(emulator):
    _emu, path = emulator
    body = MaxelbotBody(f"pty:{path}")
    try:
        q = body.sense(sample_perception())
        # The obstacle 50 cm ahead (radius 20): the middle beams (+-20 deg) meet it ~37 cm off.
        extra = q.obstacle_rel[0][1:]
        assert len(extra) >= 1
        assert np.all(extra[:, 0] > 20.0) and np.all(extra[:, 0] < 50.0)
    finally:
        body.close()


def test_command_drives_forward_and_pose_follows(emulator):
    emu, path = emulator
    body = MaxelbotBody(f"pty:{path}")
    try:
        body.act(np.array([2.0, 0.0]))
        left, right = emu.powers
        assert left == right and left > 0  # straight ahead: equal powers
        emu.advance(0.5)
        pos, _vel = body.pose()
        assert pos[0] > 1.0 and abs(pos[1]) < 0.5
        body.act(np.array([0.0, 2.0]))  # to the left (world +y): the right motor leads
        left, right = emu.powers
        assert right > left
    finally:
        body.close()


def test_motors_stop_on_stop_malformed_command_close_and_watchdog(emulator):
    emu, path = emulator
    body = MaxelbotBody(f"pty:{path}")
    body.act(np.array([2.0, 0.0]))
    assert emu.powers != (0, 0)
    body.act(np.array([np.nan, 0.0]))
    assert emu.powers == (0, 0), "a malformed command must stop the motors"
    body.act(np.array([2.0, 0.0]))
    body.stop()
    assert emu.powers == (0, 0)
    body.act(np.array([2.0, 0.0]))
    emu.advance(0.6)  # no command for longer than the 500 ms watchdog
    assert emu.powers == (0, 0) and emu.watchdog_tripped
    body.act(np.array([2.0, 0.0]))
    body.close()
    assert emu.powers == (0, 0), "close() must stop the motors"


def test_lost_link_is_not_an_error_and_is_counted():
    emu = Emulator()
    path = emu.start()
    body = MaxelbotBody(f"pty:{path}", timeout=0.05, retries=0)
    emu.stop()  # the board goes away
    body.act(np.array([2.0, 0.0]))  # must not raise
    assert body.pose() is None and body.faults >= 1
    body.stop()
    body.close()


def test_open_body_reads_settings_and_rejects_bad_ones(emulator):
    _emu, path = emulator
    body = open_body(f"pty:{path}?scale=2&ppu=10")
    assert body.scale == 2.0 and body.ppu == 10.0
    body.close()
    with pytest.raises(ValueError):
        open_body(f"pty:{path}?scale=big")


def test_daedalus_emulate_serves_a_scenario_on_a_pty_and_stops_on_sigterm():
    import signal
    import subprocess
    import sys

    p = subprocess.Popen([sys.executable, "-m", "daedalus", "emulate", "maxelbot", "--robot", "2",
                          "--noise", "0"], stdout=subprocess.PIPE, text=True)
    try:
        path = p.stdout.readline().strip()
        assert path.startswith("/dev/"), path
        body = MaxelbotBody(f"pty:{path}")
        body.act(np.array([2.0, 0.0]))
        assert body.pose() is not None and body.faults == 0
        body.close()
    finally:
        p.send_signal(signal.SIGTERM)
        assert p.wait(timeout=10) == 0
