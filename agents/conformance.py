"""The body conformance test, shipped with the package: every body must pass it.

``body_api_test(make_body, dim=2)`` drives a fresh body through the contract of
``agents.body.Body`` and raises ``AssertionError`` naming the broken rule. The project's
tests run it on the simulated body and on the Maxelbot body over the board emulator;
anyone writing a new body (another robot) runs it on theirs.
"""

from __future__ import annotations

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


def body_api_test(make_body: Callable[[], Body], dim: int = 2) -> None:
    """Run the contract on a body from ``make_body()``; the body is closed at the end."""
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
        body.act(np.array([2.0, 0.5, 0.0][:dim]))
        body.act(np.zeros(dim))
        body.act(np.full(dim, np.nan))  # malformed: must not raise, must not drive
        body.act(np.array([1e9] + [0.0] * (dim - 1)))  # absurd: must not raise
        pose = body.pose()
        if body.external_pose:
            assert pose is not None, "an external-pose body reports its pose"
        if pose is not None:
            pos, vel = pose
            assert np.shape(pos) == (dim,) and np.shape(vel) == (dim,), "pose is ((D,), (D,))"
            assert np.all(np.isfinite(pos)) and np.all(np.isfinite(vel)), "pose is finite"
        body.stop()
        body.stop()  # idempotent
    finally:
        body.close()
    body.stop()  # still safe after close
