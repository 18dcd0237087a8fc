"""One road from a learner kind plus options to its configuration: the command line,
the experiments' curves and cells and the API give the same ``LearnerConfig``."""

from __future__ import annotations

import argparse

import pytest

from agents.learner import LearnerConfig
from agents.learner_kinds import LEARNERS, learner_of
from daedalus.cli.errors import UserError
from daedalus.cli.worldopts import add_learner_options, learner_setup
from observer.experiments.culdesac import PANIC_RATE, Cell
from observer.experiments.online import Curve
from world import scenario


def _cli(*argv: str):
    p = argparse.ArgumentParser()
    add_learner_options(p)
    return learner_setup(p.parse_args(list(argv)), scenario.load("corridor"))[1]


def test_each_kind_sets_what_the_thesis_gives_it():
    assert learner_of("none") is None
    obstacle, mutate, receive = (learner_of(k) for k in ("obstacle", "mutate", "receive"))
    assert (obstacle.copy_obstacle, obstacle.survival) == (True, "none")
    assert (mutate.survival, mutate.panic_rate) == ("mutate", 0.05)
    assert (receive.survival, receive.panic_rate) == ("receive", None)
    assert LEARNERS == ("none", "obstacle", "mutate", "receive")


def test_the_cli_a_curve_and_the_api_give_the_same_configuration():
    want = learner_of("receive", ("gas", "warn"), extended=True, patience=45)
    assert _cli("--learner", "receive", "--gas", "--warn", "--extended",
                "--patience", "45") == want
    assert Curve("c", "receive", 0.05, extended=True, switches=("gas", "warn"),
                 learner_options={"patience": 45}).learner_config() == want
    assert want == LearnerConfig(survival="receive", panic_rate=None, gas=True, warn=True,
                                 extended=True, patience=45)


def test_a_culdesac_cell_takes_the_same_road():
    panic = Cell("particle", "panic", "range", 40).learner()
    assert panic == learner_of("mutate", panic_rate=PANIC_RATE, patience=40,
                               mutation="range")
    gas = Cell("particle", "gas", None, 30).learner()
    assert (gas.survival, gas.gas, gas.panic_rate) == ("receive", True, 0.0)


def test_an_option_wins_over_the_kind_and_a_bad_one_is_named():
    assert learner_of("mutate", panic_rate=0.2).panic_rate == 0.2
    with pytest.raises(ValueError, match="unknown learner option 'patiance'"):
        learner_of("mutate", patiance=3)
    with pytest.raises(ValueError, match="learner 'teach'"):
        learner_of("teach")
    with pytest.raises(ValueError, match="unknown switch 'fly'"):
        learner_of("mutate", ("fly",))
    with pytest.raises(UserError, match="learner options"):
        _cli("--learner", "mutate", "--mutation-reading", "range", "--allele-sigma", "-1")


def test_every_learner_choice_has_one_shape_and_is_dispatched_by_its_name():
    """A mind's learner is a name and its settings, whichever learner it is: DAEDALUS's
    settings are their own choice, and the same settings wrapped as a LearnerChoice of
    that name learn exactly the same (no dispatch on the type)."""
    import numpy as np

    from agents import params
    from agents.learner_registry import BUILTIN, LearnerChoice, name_of
    from world.online import OnlineEngine, OnlineSetup

    lc = learner_of("receive", ("gas",), patience=5)
    assert (lc.name, lc.settings, name_of(lc)) == (BUILTIN, lc, BUILTIN)
    sc = scenario.load("corridor", robots_count=12, world_steps=40)
    base = params.load("lj")
    runs = []
    for choice in (lc, LearnerChoice(BUILTIN, lc)):
        eng = OnlineEngine(sc, [3, 4], OnlineSetup(base, choice, 0.2))
        for _ in range(40):
            eng.step()
        runs.append((eng.state.rules.copy(), eng.state.rules_version.copy(),
                     eng.eng.pos.copy()))
    for a, b in zip(*runs):
        assert np.array_equal(a, b)
    assert runs[0][1].sum() > 0, "no robot changed its rules: nothing was compared"
    with pytest.raises(ValueError, match="learner choice"):
        name_of(object())
