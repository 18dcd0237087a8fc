"""Force-law genomes: named, bounded real vectors (thesis Tables 4.5 and 4.6).

A genome is a plain ``float64`` vector; its meaning is given by a :class:`GenomeSpec`.
Both laws share one layout so the batch kernel can index them the same way:
three interaction blocks (robot-robot, obstacle-robot, goal-robot) followed by the
friction ``fr``.

- Newtonian (10 alleles): per block ``[G, p, fmax]`` then ``fr``.
- Lennard-Jones (13 alleles): per block ``[eps, c, d, fmax]`` then ``fr``.

A law of your own (``agents.law_registry``) has the same layout with its own block;
its id is 2 or more and ``agents.law_registry.spec_for`` finds its spec.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NEWTONIAN = 0
LENNARD_JONES = 1
LAW_NAMES = {"newtonian": NEWTONIAN, "lj": LENNARD_JONES}

INTERACTIONS = ("rr", "or", "gr")  # robot-robot, obstacle-robot, goal-robot


@dataclass(frozen=True)
class GenomeSpec:
    """Names and bounds of one law's genome.

    ``names``: allele names, e.g. ``eps_r``; ``low``/``high``: bounds, shape ``(G,)``.
    ``block``: alleles per interaction block (3 Newtonian, 4 LJ).
    """

    law: int
    names: tuple[str, ...]
    low: np.ndarray
    high: np.ndarray
    block: int

    @property
    def size(self) -> int:
        return len(self.names)

    @property
    def friction_index(self) -> int:
        return 3 * self.block

    def indices(self, interaction: str) -> np.ndarray:
        """Allele indices of one interaction block (``rr``, ``or`` or ``gr``)."""
        k = INTERACTIONS.index(interaction)
        return np.arange(k * self.block, (k + 1) * self.block)

    def clip(self, genome: np.ndarray) -> np.ndarray:
        """Clip genomes of shape ``(..., G)`` to the bounds."""
        return np.clip(genome, self.low, self.high)

    def check(self, genome: np.ndarray) -> np.ndarray:
        """Validate shape, finiteness and bounds; return the genome as float64."""
        g = np.asarray(genome, dtype=np.float64)
        if g.shape[-1:] != (self.size,):
            raise ValueError(f"genome must have {self.size} alleles, got shape {g.shape}")
        if not np.all(np.isfinite(g)):
            raise ValueError("genome has non-finite alleles")
        bad = (g < self.low - 1e-12) | (g > self.high + 1e-12)
        if np.any(bad):
            i = int(np.argwhere(bad.reshape(-1, self.size))[0][1])
            raise ValueError(
                f"allele {self.names[i]}={g.reshape(-1, self.size)[:, i].min():g} outside "
                f"[{self.low[i]:g}, {self.high[i]:g}]"
            )
        return g

    def to_dict(self, genome: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, genome)}

    def from_dict(self, values: dict[str, float]) -> np.ndarray:
        missing = [n for n in self.names if n not in values]
        extra = [k for k in values if k not in self.names]
        if missing or extra:
            raise ValueError(f"genome keys: missing {missing}, unknown {extra}")
        return self.check(np.array([values[n] for n in self.names], dtype=np.float64))


def block_spec(law: int, per_block: list[tuple[str, float, float]]) -> GenomeSpec:
    """The spec of three blocks of ``per_block`` ``(name, low, high)`` alleles, suffixed
    ``_r``, ``_o``, ``_g``, then ``fr`` in [0, 1]."""
    names, low, high = [], [], []
    for suffix in ("r", "o", "g"):
        for name, lo, hi in per_block:
            names.append(f"{name}_{suffix}")
            low.append(lo)
            high.append(hi)
    names.append("fr")
    low.append(0.0)
    high.append(1.0)
    return GenomeSpec(law, tuple(names), np.array(low), np.array(high), len(per_block))


NEWTONIAN_SPEC = block_spec(NEWTONIAN, [("G", 100.0, 5000.0), ("p", 0.1, 2.0), ("fmax", 1.0, 5.0)])
LJ_SPEC = block_spec(
    LENNARD_JONES,
    [("eps", 1.0, 20.0), ("c", 1.0, 10.0), ("d", 1.0, 10.0), ("fmax", 1.0, 5.0)],
)
SPECS = {NEWTONIAN: NEWTONIAN_SPEC, LENNARD_JONES: LJ_SPEC}
MAX_GENES = LJ_SPEC.size  # kernels store genomes padded to this width


def pad(genomes: np.ndarray) -> np.ndarray:
    """Pad genomes ``(..., G)`` with zeros to ``(..., max(G, MAX_GENES))`` for the
    kernels (a user law's genome may be longer than the built-ins')."""
    g = np.asarray(genomes, dtype=np.float64)
    out = np.zeros(g.shape[:-1] + (max(MAX_GENES, g.shape[-1]),))
    out[..., : g.shape[-1]] = g
    return out
