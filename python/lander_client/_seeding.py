# Copyright 2026 The Lunar Lander Service Authors.
"""The client-side random generator Gymnasium's Env and VectorEnv carry (`np_random`).

The physics' randomness lives in the server (seeded by reset(seed=...)); `np_random` is the
generator code *beside* the env samples from (wrappers, exploration), and Gymnasium's checker
asserts that reset(seed=s) re-seeds it reproducibly. Without Gymnasium, FallbackEnv gives the
two env classes the same attributes Gymnasium's base classes would.
"""

from __future__ import annotations

from typing import Any, Optional, Tuple

import numpy as np

from lander_client import spaces

if spaces.HAVE_GYMNASIUM:  # pragma: no cover - not importable in the tests
    from gymnasium.utils import seeding as _gym_seeding
else:
    _gym_seeding = None


def np_random(seed: Optional[int] = None) -> Tuple[np.random.Generator, int]:
    """(generator, seed) exactly as gymnasium.utils.seeding.np_random makes them: PCG64 on a
    SeedSequence of `seed` (fresh OS entropy for None); the int is the sequence's entropy."""
    if _gym_seeding is not None:  # pragma: no cover
        return _gym_seeding.np_random(seed)
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise ValueError(f"seed must be None or a non-negative int, got {seed!r}")
    sequence = np.random.SeedSequence(seed)
    return np.random.Generator(np.random.PCG64(sequence)), int(sequence.entropy)


def reseed(env: Any, seed: Any) -> None:
    """What gymnasium.Env.reset(seed=seed) does to `env`: an int seed replaces its generator
    (a list of per-env seeds, which only vectors take, leaves it alone, as None does)."""
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        env._np_random, env._np_random_seed = np_random(int(seed))


class FallbackEnv:
    """Gymnasium's Env/VectorEnv attributes the envs inherit when Gymnasium is absent."""

    metadata: dict = {}
    render_mode: Optional[str] = None
    spec: Any = None
    _np_random: Optional[np.random.Generator] = None
    _np_random_seed: Optional[int] = None

    @property
    def np_random(self) -> np.random.Generator:
        """The env's generator; made from OS entropy on first use if reset never seeded it."""
        if self._np_random is None:
            self._np_random, self._np_random_seed = np_random()
        return self._np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        self._np_random, self._np_random_seed = value, -1

    @property
    def np_random_seed(self) -> int:
        """The seed of np_random (-1 when it was assigned rather than seeded)."""
        if self._np_random_seed is None:
            self._np_random, self._np_random_seed = np_random()
        return self._np_random_seed
