"""Every study gives the numbers it gave before it was written on the shared step loop
(``observer.stepping.run_to_end`` and its reporters): tiny runs of the offline batch,
the fitness' penalty terms, an online DAEDALUS curve, a rooms curve and a cul-de-sac
cell, summed leaf by leaf (tests/study_numbers.py), against tests/data/study-numbers.json,
written by the same code in the tree before the change (same seeds, same rows)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tests.study_numbers import studies

RECORDED = Path(__file__).parent / "data" / "study-numbers.json"


def test_every_study_gives_the_numbers_recorded_before_the_shared_loop():
    want, got = json.loads(RECORDED.read_text()), studies()
    assert set(got) == set(want)
    for study, leaves in want.items():
        assert set(got[study]) == set(leaves), study
        for path, value in leaves.items():
            have = got[study][path]
            if isinstance(value, str):
                assert have == value, (study, path)
            else:  # [sum, sum of squares, size]: equal up to a float's last bits
                assert have[2] == value[2], (study, path)
                assert np.allclose(have[:2], value[:2], rtol=1e-12, atol=0), (study, path)
