"""Newtonian and Lennard-Jones force laws (SPEC §1), the reference implementation.

Sign convention: a positive magnitude is **repulsive** (pushes the robot away from the
other body), a negative one attractive. Every magnitude is clamped to ``±fmax`` of its
interaction.

These functions are written with plain ``+ - * /`` and ``sqrt`` in a fixed evaluation
order, and the Newtonian power through ``math.pow`` (the C library's ``pow``), so the
compiled batch kernel (``world.kernel.step``) reproduces them bit for bit. numpy's own
``np.power`` uses vector math on AVX-512 machines and differs in the last bit.

Decisions (see docs/physics.md):
- LJ: ``F = 24 eps (2 d q^12 - c q^6) / r`` with ``q = D / r``, D the desired distance;
  this is Fig 3.4's ``24 eps (2 d D^12 / r^13 - c D^6 / r^7)`` with the r^-13 term
  repulsive (the text, not the figure's label).
- Newtonian: ``F = G / r^p``, repulsive for ``r < D``, attractive for ``D <= r <= 1.5 D``,
  zero beyond ``1.5 D``.
- Obstacles: distance to the obstacle centre, desired distance = the obstacle sensing
  range (``Ro + 20``, or ``Ro + 25`` with the safety zone); obstacles only repel
  (a negative magnitude becomes 0); inside the safety margin the magnitude is ``fmax``.
- Goal (the scenario's ``[goal] model``, docs/physics.md):
  ``particle`` (the default): a virtual particle perceived at ``min(r, 1.5 R)`` with
  desired distance R, so far from the goal the pull is constant (the thesis' evolved
  goal law, Figs 4.10, 4.13) and near it the swarm settles around the goal instead of
  collapsing onto it; ``constant``: a pull of magnitude ``fmax_g`` at any distance, no
  desired distance (the thesis' text, lines 610, 668, 723, 793, 834, 1460 of the seed);
  ``true-distance``: the goal law at the true distance r, no cap.

A law of your own (id >= 2, ``agents.law_registry``) supplies its pair magnitude; the
rest (obstacles repel only, the safety zone, the goal models) applies to it unchanged,
with the last allele of each block as its fmax. The Newtonian cut-off is Newtonian's.
"""

from __future__ import annotations

import math

import numpy as np

from agents.genome import LENNARD_JONES, NEWTONIAN
from agents.law_table import user_law

NEWTONIAN_CUTOFF = 1.5  # Newtonian force is zero beyond 1.5 x desired distance
GOAL_APPARENT_RANGE = 1.5  # goal perceived at most 1.5 R away (the particle model)
GOAL_PARTICLE, GOAL_CONSTANT, GOAL_TRUE_DISTANCE = 0, 1, 2
GOAL_MODELS = {"particle": GOAL_PARTICLE, "constant": GOAL_CONSTANT,
               "true-distance": GOAL_TRUE_DISTANCE}


def _pow(r: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Elementwise ``r ** p`` through libm ``pow`` (bit-identical to the kernel)."""
    r, p = np.broadcast_arrays(np.asarray(r, np.float64), np.asarray(p, np.float64))
    out = np.empty(r.shape)
    flat_r, flat_p, flat_o = r.ravel(), p.ravel(), out.reshape(-1)
    for i in range(flat_r.size):
        flat_o[i] = math.pow(flat_r[i], flat_p[i])
    return out


def pair_magnitude(
    law: int, genome: np.ndarray, base: int, r: np.ndarray, desired: np.ndarray
) -> np.ndarray:
    """Signed, clamped magnitude of one interaction block.

    genome: ``(..., G)``; base: index of the block's first allele; r, desired: ``(...)``
    distances in world units (r > 0). Returns ``(...)``, positive = repulsive. The
    Newtonian cut-off is not applied here (see :func:`robot_robot`).
    """
    g = np.asarray(genome, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    if law != LENNARD_JONES and law != NEWTONIAN:
        return _user_pair(law, g, base, r, desired)
    if law == LENNARD_JONES:
        eps, c, d, fmax = g[..., base], g[..., base + 1], g[..., base + 2], g[..., base + 3]
        inv = 1.0 / r
        q = desired * inv
        q2 = q * q
        q6 = q2 * q2 * q2
        q12 = q6 * q6
        f = 24.0 * eps * (2.0 * d * q12 - c * q6) * inv
    else:
        big_g, p, fmax = g[..., base], g[..., base + 1], g[..., base + 2]
        mag = big_g / _pow(r, p)
        f = np.where(r < desired, mag, -mag)
    return np.minimum(np.maximum(f, -fmax), fmax)


def _user_pair(law: int, g: np.ndarray, base: int, r: np.ndarray, desired) -> np.ndarray:
    """A registered law's magnitude, its genome size and output shape checked."""
    user = user_law(law)
    if g.shape[-1:] != (user.spec.size,):
        raise ValueError(f"law {user.name!r}: genome must have {user.spec.size} alleles, "
                         f"got shape {g.shape}")
    f = np.asarray(user.pair_magnitude(g, base, r, np.asarray(desired, np.float64)),
                   dtype=np.float64)
    want = np.broadcast_shapes(g.shape[:-1], r.shape, np.shape(desired))
    if f.shape != want:
        raise ValueError(f"law {user.name!r}: pair_magnitude returned shape {f.shape}, "
                         f"expected {want}")
    return f


def _block(law: int) -> int:
    return 4 if law == LENNARD_JONES else 3 if law == NEWTONIAN else user_law(law).spec.block


def robot_robot(law: int, genome, r, desired):
    """Robot-robot magnitude (block 0); Newtonian zero beyond 1.5 x desired."""
    f = pair_magnitude(law, genome, 0, r, desired)
    if law == NEWTONIAN:
        f = np.where(r <= NEWTONIAN_CUTOFF * desired, f, 0.0)
    return f


def obstacle_robot(law: int, genome, r, sense_range, safety_inner):
    """Obstacle-robot magnitude (block 1): repulsive only, fmax inside ``safety_inner``.

    r: distance to the obstacle centre; sense_range: the desired distance (Ro + 20 or
    Ro + 25); safety_inner: 0 without the safety zone, else Ro + 10 (20 for Ro = 10).
    """
    spec_block = _block(law)
    f = pair_magnitude(law, genome, spec_block, r, sense_range)
    f = np.maximum(f, 0.0)
    fmax = np.asarray(genome, dtype=np.float64)[..., 2 * spec_block - 1]
    return np.where(r < safety_inner, fmax, f)


def acted_alleles(size: int, block: int, model: int) -> np.ndarray:
    """Which alleles ``(size,)`` bool a mind's forces read under the goal ``model``: all,
    but under ``constant`` the goal-robot block is ``fmax_g`` alone (:func:`goal_robot`),
    so its other alleles change nothing the robot does."""
    used = np.ones(size, bool)
    if model == GOAL_CONSTANT:
        used[2 * block:3 * block - 1] = False
    return used


def goal_robot(law: int, genome, r, desired, model: int = GOAL_PARTICLE):
    """Goal-robot magnitude (block 2) under the goal ``model`` (:data:`GOAL_MODELS`).

    particle: the law at ``min(r, 1.5 desired)``; constant: ``-fmax_g`` (attractive) at
    every r, broadcast to r's shape; true-distance: the law at r.
    """
    block = _block(law)
    if model == GOAL_CONSTANT:
        fmax = np.asarray(genome, dtype=np.float64)[..., 3 * block - 1]
        return -np.broadcast_to(fmax, np.broadcast_shapes(np.shape(fmax), np.shape(r)))
    if model == GOAL_TRUE_DISTANCE:
        return pair_magnitude(law, genome, 2 * block, r, desired)
    if model != GOAL_PARTICLE:
        raise ValueError(f"goal model must be one of {sorted(GOAL_MODELS.values())}, "
                         f"got {model!r}")
    r_eff = np.minimum(r, GOAL_APPARENT_RANGE * desired)
    return pair_magnitude(law, genome, 2 * block, r_eff, desired)
