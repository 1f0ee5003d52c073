"""Random-number helpers: one ``numpy.random.Generator`` per entry point, spawned per consumer."""

from __future__ import annotations

import numpy as np

SeedLike = int | np.random.Generator | None


def make_rng(seed: SeedLike) -> np.random.Generator:
    """Return a Generator for ``seed`` (an int, an existing Generator, or None for fresh entropy)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is not None and (not isinstance(seed, int | np.integer) or isinstance(seed, bool)):
        raise TypeError(f"seed must be an int, a numpy Generator or None, got {type(seed).__name__}")
    return np.random.default_rng(seed)


def spawn_rngs(rng: np.random.Generator, n: int) -> list[np.random.Generator]:
    """Return ``n`` independent child Generators of ``rng`` (deterministic given ``rng``'s state)."""
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    return list(rng.spawn(n))


def sklearn_seed(rng: np.random.Generator) -> int:
    """Draw an int seed for libraries (scikit-learn) that do not take a Generator."""
    return int(rng.integers(0, 2**31 - 1))
