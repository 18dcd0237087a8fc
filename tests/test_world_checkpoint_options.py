"""The world's checkpoint interval: a command-line option, kept in the checkpoint so that a
resumed world checkpoints as often as the run it continues."""

from __future__ import annotations

import subprocess
import sys

from agents.params import load as load_params
from world import checkpoint, scenario
from world.process import World, WorldOptions


def test_a_resumed_world_keeps_the_checkpoint_interval(tmp_path):
    sc = scenario.load("corridor", robots_count=3)
    w = World(WorldOptions(scenario=sc, run="ck", seed=4, rules=load_params("lj"),
                           run_dir=tmp_path, checkpoint_every=0.25))
    checkpoint.save(w, 0)
    assert checkpoint.options(tmp_path).checkpoint_every == 0.25


def test_a_negative_interval_is_one_line():
    p = subprocess.run([sys.executable, "-m", "daedalus", "world", "--checkpoint-every", "-1",
                        "--max-ticks", "1"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "--checkpoint-every" in lines[0], p.stderr
