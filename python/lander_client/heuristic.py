# Copyright 2026 The Lunar Lander Service Authors.
"""Gymnasium's heuristic LunarLander controller (the one server/sim/heuristic.cc ports), for
one observation or a batch. Computed in float64 from the float32 observation, as NumPy 1.x
promotes float32 scalars combined with Python floats, so its actions match the C++ port's.
"""

import numpy as np
from numpy.typing import ArrayLike


def _targets(obs):
    s = np.asarray(obs, np.float32).astype(np.float64)
    angle_targ = np.clip(s[..., 0] * 0.5 + s[..., 2] * 1.0, -0.4, 0.4)  # point to the centre
    hover_targ = 0.55 * np.abs(s[..., 0])  # target height
    angle_todo = (angle_targ - s[..., 4]) * 0.5 - s[..., 5] * 1.0
    hover_todo = (hover_targ - s[..., 1]) * 0.5 - s[..., 3] * 0.5
    contact = (s[..., 6] != 0) | (s[..., 7] != 0)  # after touch-down: only slow the fall
    angle_todo = np.where(contact, 0.0, angle_todo)
    hover_todo = np.where(contact, -s[..., 3] * 0.5, hover_todo)
    return angle_todo, hover_todo


def heuristic_actions(obs: ArrayLike) -> np.ndarray:
    """Discrete actions (0 noop, 1 left, 2 main, 3 right), int64, one per row of `obs`
    (shape (8,) gives a scalar array)."""
    angle, hover = _targets(obs)
    return np.select([(hover > np.abs(angle)) & (hover > 0.05), angle < -0.05, angle > 0.05],
                     [2, 3, 1], 0).astype(np.int64)


def heuristic_continuous_actions(obs: ArrayLike) -> np.ndarray:
    """Continuous actions [main, lateral] in [-1, 1], float64, shape obs.shape[:-1] + (2,)."""
    angle, hover = _targets(obs)
    return np.stack([np.clip(hover * 20 - 1, -1.0, 1.0), np.clip(-angle * 20, -1.0, 1.0)],
                    axis=-1)
