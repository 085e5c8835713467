# Copyright 2026 The Lunar Lander Service Authors.
"""RemoteEnv: one LunarLander-v3 on lander-server with gymnasium.Env's contract, as
gymnasium.make("LunarLander-v3") gives it (TimeLimit at 1,000 steps by default).

    with RemoteEnv("127.0.0.1:50051") as env:
        obs, info = env.reset(seed=0)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

It is a vector of one env with autoreset DISABLED, so after an episode ends, step() raises
FailedPreconditionError until reset() is called (Gymnasium would let the physics run on).
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Tuple

import numpy as np

from lander_client import _seeding
from lander_client import connection as conn
from lander_client import registration
from lander_client import spaces
from lander_client._stream_owner import StreamOwner
from lander_client.vector_env import RENDER_FPS, RemoteVectorEnv

if spaces.HAVE_GYMNASIUM:  # pragma: no cover
    import gymnasium
    _EnvBase = gymnasium.Env
else:
    _EnvBase = _seeding.FallbackEnv


class RemoteEnv(StreamOwner, _EnvBase):
    """A single remote env. Keywords as RemoteVectorEnv's (env options, render_mode,
    connection options), without num_envs, autoreset_mode and streams."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS}

    def __init__(self, address: str = conn.DEFAULT_ADDRESS, **kwargs: Any) -> None:
        for key in ("num_envs", "autoreset_mode", "streams"):
            if key in kwargs:
                raise TypeError(f"RemoteEnv takes no {key!r}: it is one env; use "
                                f"RemoteVectorEnv for several")
        self._vector = RemoteVectorEnv(1, address, autoreset_mode=spaces.AutoresetMode.DISABLED,
                                       **kwargs)
        self.observation_space = self._vector.single_observation_space
        self.action_space = self._vector.single_action_space
        self.render_mode = self._vector.render_mode
        self.max_episode_steps = self._vector.max_episode_steps
        self.continuous = self._vector.continuous
        # gymnasium.make replaces this with the registered id's spec.
        self.spec = registration.direct_spec(self.continuous, dict(kwargs, address=address),
                                             self.max_episode_steps)

    @property
    def unwrapped(self) -> RemoteEnv:
        return self

    @property
    def closed(self) -> bool:
        return self._vector.closed

    @property
    def stats(self):
        """What resumption did (lander_client._journal.ResumeStats): see RemoteVectorEnv."""
        return self._vector.stats

    def reset(self, *, seed: Optional[int] = None,
              options: Optional[Dict[str, Any]] = None) -> Tuple[np.ndarray, Dict[str, Any]]:
        """(observation (8,) float32, info {}). seed: None or a non-negative int; an int also
        re-seeds np_random, as gymnasium.Env.reset does (after the server accepted it)."""
        obs, _ = self._vector.reset(seed=None if seed is None else [seed])
        _seeding.reseed(self, seed)
        return obs[0], {}

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, Dict[str, Any]]:
        """(observation, reward float, terminated bool, truncated bool, info {})."""
        shaped = np.asarray(action).reshape(1, 2) if self.continuous else np.asarray(action).reshape(1)
        obs, rewards, terminated, truncated, _ = self._vector.step(shaped)
        return obs[0], float(rewards[0]), bool(terminated[0]), bool(truncated[0]), {}

    def render(self) -> np.ndarray:
        """The current frame, (400, 600, 3) uint8. Needs render_mode="rgb_array"."""
        return self._vector.render()[0]

    def close(self) -> None:
        vector = getattr(self, "_vector", None)
        if vector is not None:
            vector.close()

    def __del__(self):
        pass  # the vector's own __del__ ends its stream


    def __repr__(self) -> str:
        return f"RemoteEnv(address={self._vector.connection.address!r}, continuous={self.continuous})"
