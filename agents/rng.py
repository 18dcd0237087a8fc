"""Counter-based randomness keyed by (seed, robot, tick, purpose), never by layout.

Every random draw in daedalus is a pure function of its key, so the same robot at the
same tick draws the same number whether it runs alone in an agent process, inside a
batch of 100 environments, or on a Maxelbot. The mixer is SplitMix64's finaliser; the
compiled kernel (``world.kernel.step``) carries a bit-identical copy.

Uniform draws use only integer operations and one exact scaling, so numpy and numba
agree bit for bit. Gaussian draws (Box-Muller) use numpy's ``log``/``cos``; they are
layout-independent within numpy (elementwise) and are only ever drawn by numpy code.
"""

from __future__ import annotations

import numpy as np

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53

# Purposes: one stream per use, so adding a draw somewhere never shifts another.
PURPOSE = {
    "scenario": 1,
    "init_rules": 2,
    "mutation": 3,
    "sensor_noise": 4,
    "actuation_noise": 5,
    "panic": 6,
    "choice": 7,
    "start": 8,
    "spin": 9,
    "crossover": 10,
    "selection": 11,
    "ea_init": 12,
    "gas": 13,
    "probe": 14,
}


def _mix(z: np.ndarray) -> np.ndarray:
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


def _u64(x) -> np.ndarray:
    return np.asarray(x, dtype=np.int64).astype(np.uint64)


def key(seed, robot, tick, purpose: int, extra=0) -> np.ndarray:
    """A 64-bit key per element of the broadcast of the inputs (all integers >= 0)."""
    with np.errstate(over="ignore"):
        z = _mix(_u64(seed) * _GOLDEN + _u64(purpose))
        z = _mix(z + _u64(robot) * _GOLDEN)
        z = _mix(z + _u64(tick) * _GOLDEN)
        z = _mix(z + _u64(extra) * _GOLDEN)
    return z


def uniform(seed, robot, tick, purpose: int, n: int, extra=0) -> np.ndarray:
    """Uniform draws in [0, 1): shape ``broadcast(robot, tick, extra).shape + (n,)``."""
    k = key(seed, robot, tick, purpose, extra)[..., None]
    with np.errstate(over="ignore"):
        z = _mix(k + np.arange(1, n + 1, dtype=np.uint64) * _GOLDEN)
    return (z >> _S11).astype(np.float64) * _TO_UNIT


def normal(seed, robot, tick, purpose: int, n: int, extra=0) -> np.ndarray:
    """Standard normal draws, shape ``broadcast(...).shape + (n,)`` (Box-Muller)."""
    u = uniform(seed, robot, tick, purpose, 2 * n, extra)
    u1 = 1.0 - u[..., :n]  # (0, 1]: log is finite
    u2 = u[..., n:]
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


def derive_seed(seed: int, index: int, purpose: int = PURPOSE["scenario"]) -> int:
    """A child seed (63-bit, non-negative) for environment ``index`` of a run."""
    return int(key(seed, index, 0, purpose) >> np.uint64(1))


def generator(seed: int, *words: int) -> np.random.Generator:
    """A numpy Generator for bulk draws (scenario layout), keyed like :func:`key`."""
    z = int(key(seed, words[0] if words else 0, words[1] if len(words) > 1 else 0,
                words[2] if len(words) > 2 else 0))
    return np.random.Generator(np.random.Philox(key=z))
