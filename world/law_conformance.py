"""The force-law conformance test, shipped with the package: every law must pass it.

``check_law(law)`` takes a :class:`agents.law_registry.ForceLaw` (or a name that
``get_law`` resolves) and raises ``AssertionError`` naming the broken rule:

- the pair magnitude is finite, has the broadcast shape of its inputs, stays within
  ``±fmax`` (the block's last allele) and is deterministic;
- a genome of the wrong size, or outside the bounds, is refused with ``ValueError``;
- the same seeds give the same trajectory, and the robots move;
- the agent-process path (``mind_step`` on one robot at a time) and the vectorized mind
  step give the same commands, and those commands moved by ``BatchEngine.apply`` give
  ``BatchEngine(mode="reference")`` bit for bit;
- where the law has a compiled kernel, kernel == reference bit for bit.

It lives in ``world`` (not beside the body test in ``agents.conformance``) because it
drives the batch engine, and ``agents`` imports nothing of ``world``.
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np

from agents import laws, params
from agents.law_registry import ForceLaw, get_law, law_key
from agents.mind import mind_step
from agents.perception import Perception
from world import scenario
from world.engine import BatchEngine
from world.kernel.factory import BUILT_IN


def sample_genomes(law: ForceLaw, k: int = 16, seed: int = 0) -> np.ndarray:
    """``(k, G)`` genomes drawn uniformly inside the law's bounds."""
    rng = np.random.default_rng(seed)
    return law.spec.low + rng.random((k, law.spec.size)) * (law.spec.high - law.spec.low)


def rules_of(law: ForceLaw) -> np.ndarray:
    """The law's default rules ``(G,)`` (shipped set or ``default_rules``), else the
    middle of its bounds."""
    try:
        return params.load(law_key(law.id))
    except ValueError:
        return (law.spec.low + law.spec.high) / 2.0


def _check_magnitude(law: ForceLaw) -> None:
    g = sample_genomes(law)[:, None, :]  # (K, 1, G)
    r = np.linspace(1.0, 200.0, 41)[None, :]  # (1, R)
    desired = np.full(r.shape, 50.0)
    for block in range(3):
        base = block * law.spec.block
        f = laws.pair_magnitude(law.id, g, base, r, desired)
        assert f.shape == (g.shape[0], r.shape[1]), f"pair_magnitude shape {f.shape}"
        assert np.all(np.isfinite(f)), "pair_magnitude must be finite for r > 0"
        fmax = g[..., base + law.spec.block - 1]
        assert np.all(np.abs(f) <= fmax), "pair_magnitude must be clamped to ±fmax"
        again = laws.pair_magnitude(law.id, g, base, r, desired)
        assert np.array_equal(f, again), "pair_magnitude must be deterministic"


def _refuses(make, what: str) -> None:
    try:
        make()
    except ValueError:
        return
    raise AssertionError(f"{what} must raise ValueError")


def _run(sc, seeds, rules, mode: str, steps: int) -> BatchEngine:
    eng = BatchEngine(sc, seeds, rules, mode=mode)
    for _ in range(steps):
        eng.step()
    return eng


def check_law(law: ForceLaw | str, steps: int = 25, robots: int = 8) -> dict:
    """Run the conformance checks on ``law``; returns ``{"moved": mean displacement}``."""
    law = get_law(law) if not isinstance(law, ForceLaw) or law.id < 0 else law
    spec = law.spec
    assert spec.size == 3 * spec.block + 1, "genome layout: three blocks then fr"
    _check_magnitude(law)
    sc = scenario.load("field", controller_law=law_key(law.id), robots_count=robots,
                       obstacles_count=15, world_steps=max(steps, 2))
    rules = rules_of(law)
    seeds = [3, 11]
    _refuses(lambda: BatchEngine(sc, seeds, np.ones(spec.size + 1)), "a genome of wrong size")
    _refuses(lambda: BatchEngine(sc, seeds, spec.high + 1.0), "a genome out of bounds")
    if law.kernel != BUILT_IN:  # a user law's magnitude is checked on the way in
        _refuses(lambda: laws.pair_magnitude(law.id, np.ones(spec.size + 1), 0, np.ones(2),
                                             np.ones(2)), "pair_magnitude on a wrong-size genome")

    a = _run(sc, seeds, rules, "reference", steps)
    b = _run(sc, seeds, rules, "reference", steps)
    assert np.array_equal(a.pos, b.pos) and np.array_equal(a.vel, b.vel), \
        "the same seeds must give the same trajectory"
    start = np.stack([lay.start for lay in a.layouts])
    moved = float(np.linalg.norm(a.pos - start, axis=-1).mean())
    assert moved > 0.0, "the robots must move"
    if law.kernel is not None:
        k = _run(sc, seeds, rules, "kernel", steps)
        assert np.array_equal(k.pos, a.pos) and np.array_equal(k.vel, a.vel), \
            "the compiled kernel must equal the reference bit for bit"
    else:
        _refuses(lambda: BatchEngine(sc, seeds, rules, mode="kernel"),
                 "mode='kernel' on a law without a kernel")
        assert BatchEngine(sc, seeds, rules).mode == "reference", "no kernel: reference"

    ref = BatchEngine(sc, seeds, rules, mode="reference")
    mine = BatchEngine(sc, seeds, rules, mode="reference")
    for _ in range(steps):
        commands = np.zeros((mine.B, mine.N, mine.D))
        for e in range(mine.B):
            p = mine.perception(e)
            mine.minds[e], commands[e], _ = mind_step(mine.minds[e], p, None, mine.tick,
                                                      mine.cfg)
            for i in range(mine.N):  # one robot: the agent process's path
                _, c, _ = mind_step(mine.minds[e].select(np.array([i])), _one(p, i), None,
                                    mine.tick, mine.cfg)
                assert np.array_equal(c[0], commands[e, i]), \
                    "one robot's mind step must equal the vectorized one"
        mine.apply(commands, np.ones((mine.B, mine.N), bool))
        ref.step()
        assert np.array_equal(mine.pos, ref.pos), \
            "mind_step + apply must equal BatchEngine(mode='reference')"
    return {"moved": moved}


def _one(p: Perception, i: int) -> Perception:
    """Robot ``i`` of a perception as a perception of N = 1."""
    return replace(p, **{f.name: getattr(p, f.name)[i:i + 1] for f in fields(p)})
