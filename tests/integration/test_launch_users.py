"""``daedalus launch --user 'agent-{id}'`` under the generated access control: every agent
it starts logs in as its own user, with its own password from the environment."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.integration.harness import free_port, port_open, stop_all, wait_until
from tests.integration.test_security import DEPLOY, ROOT, USERS, deployed_router_config

pytestmark = pytest.mark.integration
TICKS = 20


def _daedalus(*args, env):
    return subprocess.Popen([sys.executable, "-m", "daedalus", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _world_and_launch(tmp_path, robots: int, launch_args: list[str], passwords: dict) -> None:
    """A world of ``robots`` under the deployed ACL (tmp_path/router.json5, written by
    the caller), then ``daedalus launch`` with ``launch_args`` and only the per-user
    password variables ``passwords``; every robot must join and no tick coast."""
    port = free_port()
    ep = f"tcp/127.0.0.1:{port}"
    env = {k: v for k, v in os.environ.items() if not k.startswith("DAEDALUS_ZENOH_PASSWORD")}
    world = _daedalus("world", "--scenario", "field", "--robots", str(robots), "--run", "t",
                      "--listen", ep, "--zenoh-config", str(tmp_path / "router.json5"),
                      "--run-dir", str(tmp_path / "run"), "--max-ticks", str(TICKS),
                      "--join-timeout", "60", "--json", "--log-level", "WARNING", env=env)
    procs = [world]
    try:
        wait_until(lambda: port_open(port) or world.poll() is not None, 60, "the world's router")
        assert world.poll() is None, world.communicate(timeout=10)[1]
        launch = _daedalus("launch", *launch_args, "--run", "t", "--connect", ep,
                           "--zenoh-config", str(DEPLOY / "zenoh" / "agent.json5"),
                           "--log-dir", str(tmp_path / "logs"), env={**env, **passwords})
        procs.append(launch)
        wout, werr = world.communicate(timeout=120)
        assert world.returncode == 0, werr[-3000:]
        summary = json.loads(wout)
        assert summary["joins"] == robots and summary["world_ticks"] == TICKS, summary
        assert summary["coasted"] == 0 and summary["invalid_messages"] == 0, summary
        assert launch.wait(timeout=60) == 0, launch.communicate(timeout=10)[1][-2000:]
    finally:
        stop_all(procs)


def test_launch_gives_every_agent_its_own_user(tmp_path):
    """The ACL lets agent-K join only as K, put only K's action: both agents joining and
    no tick coasting means launch logged agent 0 in as agent-0 and agent 1 as agent-1,
    each with DAEDALUS_ZENOH_PASSWORD_AGENT_<K> (no shared DAEDALUS_ZENOH_PASSWORD)."""
    deployed_router_config(tmp_path)
    _world_and_launch(tmp_path, 2, ["--agents", "0-1", "--user", "agent-{id}"],
                      {"DAEDALUS_ZENOH_PASSWORD_AGENT_0": USERS["agent-0"],
                       "DAEDALUS_ZENOH_PASSWORD_AGENT_1": USERS["agent-1"]})


def test_launch_per_process_gives_every_host_its_group_user(tmp_path):
    """``launch --per-process 2 --user 'host-{id}'``: hosts h0-1 and h2-3 log in as
    host-h0-1 and host-h2-3 (make_acl --group subjects), take those names for their
    bundle keys, and all four robots tick with nothing coasted or refused."""
    deployed_router_config(tmp_path, agents=0, extra=("--group", "host-h0-1=0-1", "--group",
                                                      "host-h2-3=2-3"))
    _world_and_launch(tmp_path, 4, ["--agents", "0-3", "--per-process", "2", "--user",
                                    "host-{id}"],
                      {"DAEDALUS_ZENOH_PASSWORD_HOST_H0_1": USERS["host-h0-1"],
                       "DAEDALUS_ZENOH_PASSWORD_HOST_H2_3": USERS["host-h2-3"]})
