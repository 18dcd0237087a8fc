"""The values every sweep of a silent parameter takes, written once.

The thesis gives no value for the learner's patience (ticks a robot waits before it may
count as stuck) nor for the mutation's sigma (a fraction of each allele's range): the
sweep rule of docs/physics.md picks them from these values. ``daedalus experiment
online --sweep NAME`` runs one study per value (``daedalus.cli.experiment_sweep``),
``daedalus readings`` reads one artifact per value, the cul-de-sac experiment crosses
its patience cells with them, and tests/test_artifacts.py holds
docs/artifacts/regenerate.sh to one ``--sweep`` command per sweep.
"""

from __future__ import annotations

# sweep name -> (the LearnerConfig field, its values, whether they are integers)
SWEEPS = {"patience": ("patience", (5, 10, 20, 40, 80), True),
          "mutation sigma": ("allele_sigma", (0.025, 0.05, 0.1, 0.2, 0.4), False)}
PATIENCES = SWEEPS["patience"][1]
SIGMAS = SWEEPS["mutation sigma"][1]


def artifact_name(field: str, value: float) -> str:
    """The sweep artifact's file name of one value: sweep-patience-40.json."""
    return f"sweep-{field.replace('allele_', '')}-{value:g}.json"


def sweep_name(field: str) -> str:
    """A sweep's name on the command line and in its artifacts' names: the field without
    ``allele_`` (``patience``, ``sigma``)."""
    return field.replace("allele_", "")


# command-line name -> (the LearnerConfig field, its values, whether they are integers)
BY_NAME = {sweep_name(field): (field, values, integer)
           for field, values, integer in SWEEPS.values()}
