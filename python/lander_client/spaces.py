# Copyright 2026 The Lunar Lander Service Authors.
"""The spaces the envs declare. With Gymnasium importable these are `gymnasium.spaces` (so
the envs pass Gymnasium's and SB3's isinstance checks); without it, the minimal Box,
Discrete and MultiDiscrete below, which have the attributes and methods RL code reads
(shape, dtype, low/high, n/nvec, sample, contains, seed).
"""

import enum
from typing import Any

import numpy as np

try:  # pragma: no cover - Gymnasium is not a Debian package; the tests run without it
    import gymnasium
    import gymnasium.vector
    from gymnasium import spaces as _gym_spaces
    HAVE_GYMNASIUM = True
except ImportError:
    gymnasium = None
    _gym_spaces = None
    HAVE_GYMNASIUM = False


class _Space:
    def __init__(self, shape, dtype, seed=None):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self._np_random = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._np_random = np.random.default_rng(seed)
        return [seed]

    @property
    def np_random(self):
        return self._np_random

    def __contains__(self, x):
        return self.contains(x)


class Box(_Space):
    """A float box: low <= x <= high componentwise."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        shape = tuple(shape) if shape is not None else np.shape(low)
        super().__init__(shape, dtype, seed)
        self.low = np.broadcast_to(np.asarray(low, self.dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, self.dtype), shape).copy()

    def sample(self):
        return self._np_random.uniform(self.low, self.high).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and np.can_cast(x.dtype, self.dtype) and
                bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape and
                self.dtype == other.dtype and np.array_equal(self.low, other.low) and
                np.array_equal(self.high, other.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class Discrete(_Space):
    """Integers start .. start + n - 1."""

    def __init__(self, n, seed=None, start=0):
        super().__init__((), np.int64, seed)
        self.n = np.int64(n)
        self.start = np.int64(start)

    def sample(self):
        return np.int64(self.start + self._np_random.integers(self.n))

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == () and x.dtype.kind in "iu" and
                bool(self.start <= x < self.start + self.n))

    def __eq__(self, other):
        return isinstance(other, Discrete) and self.n == other.n and self.start == other.start

    def __repr__(self):
        return f"Discrete({self.n})"


class MultiDiscrete(_Space):
    """One Discrete(nvec[i]) per component: the batched form of Discrete."""

    def __init__(self, nvec, dtype=np.int64, seed=None):
        self.nvec = np.asarray(nvec, dtype)
        super().__init__(self.nvec.shape, dtype, seed)

    def sample(self):
        return self._np_random.integers(self.nvec).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and x.dtype.kind in "iu" and bool(np.all(x >= 0)) and
                bool(np.all(x < self.nvec)))

    def __eq__(self, other):
        return isinstance(other, MultiDiscrete) and np.array_equal(self.nvec, other.nvec)

    def __repr__(self):
        return f"MultiDiscrete({self.nvec})"


if HAVE_GYMNASIUM:  # pragma: no cover
    Box, Discrete, MultiDiscrete = _gym_spaces.Box, _gym_spaces.Discrete, _gym_spaces.MultiDiscrete


def batch_space(space: Any, n: int) -> Any:
    """Gymnasium's batch_space (its own when importable) for the lander's two spaces."""
    if HAVE_GYMNASIUM:  # pragma: no cover
        return gymnasium.vector.utils.batch_space(space, n)
    if isinstance(space, Discrete):
        return MultiDiscrete(np.full((n,), space.n, dtype=space.dtype), dtype=space.dtype)
    return Box(np.tile(space.low, (n,) + (1,) * len(space.shape)),
               np.tile(space.high, (n,) + (1,) * len(space.shape)), dtype=space.dtype)


class _AutoresetMode(enum.Enum):
    """Gymnasium 1.1's vector autoreset modes (same names and values)."""

    NEXT_STEP = "NextStep"
    SAME_STEP = "SameStep"
    DISABLED = "Disabled"


AutoresetMode = _AutoresetMode
if HAVE_GYMNASIUM:  # pragma: no cover
    AutoresetMode = getattr(gymnasium.vector, "AutoresetMode", _AutoresetMode)


def autoreset_mode(value: Any) -> Any:
    """The AutoresetMode for an AutoresetMode, its value ("SameStep") or its name
    ("SAME_STEP", case-insensitive)."""
    if isinstance(value, enum.Enum):
        value = value.value
    for mode in AutoresetMode:
        if value == mode.value or str(value).upper() == mode.name:
            return mode
    raise ValueError(f"unknown autoreset_mode {value!r}: use one of "
                     f"{', '.join(m.name for m in AutoresetMode)}")
