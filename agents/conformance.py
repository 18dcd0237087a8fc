"""The body conformance test, shipped with the package: every body must pass it.

``body_api_test(make_body, dim=2, advance=None)`` drives a fresh body through the contract
of ``agents.body.Body`` and raises ``AssertionError`` naming the broken rule. The project's
tests run it on the simulated body and on the Maxelbot body over the board emulator;
anyone writing a new body (another robot) runs it on theirs.

A non-finite command (NaN, +inf or -inf in any component) is *refused*: the body does
what ``stop()`` does (``stopped`` is True, the motors are off) and keeps no trace of the
command. A body that reports its pose is checked by motion: it moves under a valid
command and does not move after a refused one while ``advance`` lets time pass (so the
check moves a real robot a few centimetres).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from agents.body import Body
from agents.perception import Perception


def sample_perception(dim: int = 2) -> Perception:
    """One robot with two neighbours and one obstacle (N = 1)."""
    return Perception(
        velocity=np.array([[1.0, 0.0, 0.0][:dim]]), goal=np.array([[300.0, 40.0, 0.0][:dim]]),
        robot_rel=np.array([[[50.0, 0.0, 0.0][:dim], [0.0, 50.0, 0.0][:dim]]]),
        robot_id=np.array([[1, 2]]), robot_spin=np.zeros((1, 2), np.int8),
        obstacle_rel=np.array([[[30.0, -20.0, 0.0][:dim]]]), obstacle_radius=np.array([[10.0]]),
        hit=np.array([False]), damaged=np.array([False]), at_goal=np.array([False]),
        stage=np.array([0]), active=np.array([True]))


def _check_perception(p: Perception, dim: int) -> None:
    assert isinstance(p, Perception), "sense() must return a Perception"
    assert p.n == 1 and p.dim == dim, "sense() must keep N = 1 and the dimension"
    assert p.obstacle_rel.shape[:2] == p.obstacle_radius.shape, "obstacle arrays disagree"
    assert p.robot_rel.shape[:2] == p.robot_id.shape, "robot arrays disagree"
    for name in ("velocity", "goal", "robot_rel", "obstacle_rel", "obstacle_radius"):
        assert np.all(np.isfinite(getattr(p, name))), f"sense() produced non-finite {name}"


def _position(body: Body, dim: int) -> np.ndarray:
    pose = body.pose()
    assert pose is not None, "a body that reports its pose keeps reporting it"
    pos = np.asarray(pose[0], np.float64)
    assert pos.shape == (dim,) and np.all(np.isfinite(pos)), "pose is finite ((D,), (D,))"
    return pos


def non_finite_commands(dim: int = 2) -> list[np.ndarray]:
    """The malformed commands every body must refuse: all NaN, one NaN, +inf, -inf."""
    rest = [0.0] * (dim - 1)
    return [np.full(dim, np.nan), np.array([1.0] * (dim - 1) + [np.nan]),
            np.array([np.inf] + rest), np.array([-np.inf] + rest)]


def body_api_test(make_body: Callable[[], Body], dim: int = 2,
                  advance: Callable[[float], None] | None = None, drive_s: float = 0.3) -> None:
    """Run the contract on a body from ``make_body()``; the body is closed at the end.

    ``advance(seconds)`` lets the body's time pass (the board emulator's ``advance``;
    default ``time.sleep``, for real hardware); it is used only if the body reports a
    pose, for ``drive_s`` seconds at a time.
    """
    wait = advance if advance is not None else time.sleep
    body = make_body()
    try:
        assert isinstance(body.kind, str) and body.kind, "a body has a kind name"
        assert isinstance(body.external_pose, bool), "external_pose is a bool"
        p = sample_perception(dim)
        before = {k: np.array(v, copy=True) for k, v in p.__dict__.items()}
        q = body.sense(p)
        _check_perception(q, dim)
        for k, v in before.items():
            assert np.array_equal(getattr(p, k), v), f"sense() must not modify its input ({k})"
        # The world's obstacles survive the merge (a body may only add what it senses).
        assert q.obstacle_rel.shape[1] >= 1, "sense() dropped the world's obstacle"
        drive = np.array([2.0, 0.5, 0.0][:dim])
        has_pose = body.external_pose or body.pose() is not None
        body.act(drive)
        assert body.stopped is False, "a valid non-zero command drives (stopped is False)"
        moved = 0.0
        if has_pose:  # the motion check below is meaningful only if a valid command moves
            a = _position(body, dim)
            wait(drive_s)
            moved = float(np.linalg.norm(_position(body, dim) - a))
            assert moved > 0.0, f"a valid command must move the body (no motion in {drive_s} s)"
        body.act(np.zeros(dim))
        for bad in non_finite_commands(dim):
            body.act(drive)
            assert body.stopped is False, "a valid non-zero command drives (stopped is False)"
            body.act(bad)  # malformed: must not raise, must be refused
            assert body.stopped is True, f"a non-finite command {bad} must be refused (stop)"
            if has_pose:
                a = _position(body, dim)
                wait(drive_s)
                still = float(np.linalg.norm(_position(body, dim) - a))
                assert still <= 0.01 * moved, (
                    f"a refused command {bad} must not drive: moved {still:g} in {drive_s} s "
                    f"(a valid command moved {moved:g})")
        body.act(np.array([1e9] + [0.0] * (dim - 1)))  # absurd: must not raise
        pose = body.pose()
        if body.external_pose:
            assert pose is not None, "an external-pose body reports its pose"
        if pose is not None:
            pos, vel = pose
            assert np.shape(pos) == (dim,) and np.shape(vel) == (dim,), "pose is ((D,), (D,))"
            assert np.all(np.isfinite(pos)) and np.all(np.isfinite(vel)), "pose is finite"
        body.stop()
        assert body.stopped is True, "stop() stops"
        body.stop()  # idempotent
    finally:
        body.close()
    body.stop()  # still safe after close
