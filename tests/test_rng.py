"""Counter-based randomness: keyed by (seed, robot, tick, purpose), never by layout."""

from __future__ import annotations

import numpy as np

from agents import rng
from world.kernel import rng as kernel_rng


def test_uniform_does_not_depend_on_layout():
    ids = np.arange(50)
    batch = rng.uniform(7, ids, 12, rng.PURPOSE["mutation"], 13)
    for i in (0, 17, 49):
        alone = rng.uniform(7, np.array([i]), 12, rng.PURPOSE["mutation"], 13)[0]
        assert np.array_equal(batch[i], alone)


def test_normal_does_not_depend_on_layout_and_is_standard():
    batch = rng.normal(3, np.arange(2000), 5, rng.PURPOSE["mutation"], 8)
    alone = rng.normal(3, np.array([1234]), 5, rng.PURPOSE["mutation"], 8)[0]
    assert np.array_equal(batch[1234], alone)
    assert abs(batch.mean()) < 0.03 and abs(batch.std() - 1.0) < 0.03


def test_streams_differ_by_every_key_word():
    base = rng.uniform(1, 2, 3, 4, 4)
    for args in [(9, 2, 3, 4), (1, 9, 3, 4), (1, 2, 9, 4), (1, 2, 3, 9)]:
        assert not np.array_equal(base, rng.uniform(*args, 4))


def test_kernel_hash_matches_numpy():
    for seed, robot, tick, purpose, extra in [(0, 0, 0, 0, 0), (2**40 + 3, 77, 1999, 4, 12),
                                             (12345, 9999, 10**6, 15, 0)]:
        k = rng.key(seed, robot, tick, purpose, extra)
        assert int(kernel_rng.key(seed, robot, tick, purpose, extra)) == int(k)
        u = rng.uniform(seed, robot, tick, purpose, 3, extra)
        # np.uint64: a plain Python int would be typed int64 and promote to float.
        kk = np.uint64(int(kernel_rng.key(seed, robot, tick, purpose, extra)))
        assert [kernel_rng.uniform1(kk, i) for i in (1, 2, 3)] == list(u)
