# Copyright 2026 The Lunar Lander Service Authors.
"""lander_client: Gymnasium's LunarLander-v3 served by lander-server, as a Gymnasium vector
env (RemoteVectorEnv), a single env (RemoteEnv) and a Stable-Baselines3 VecEnv (SB3VecEnv).

    import gymnasium, lander_client    # importing lander_client registers its ids
    env = gymnasium.make("lander_client/LunarLander-v3", address="127.0.0.1:50051")
    envs = gymnasium.make_vec("lander_client/LunarLander-v3", num_envs=64,
                              address="127.0.0.1:50051")

Without Gymnasium, lander_client.make / make_vec take the same arguments.

See docs/python.md for the API, the error mapping and the autoreset modes.
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Sequence

from lander_client.connection import DEFAULT_ADDRESS, ConnectionOptions
from lander_client.env import RemoteEnv
from lander_client.errors import (AbortedError, DeadlineExceededError, FailedPreconditionError,
                                  InvalidArgumentError, LanderError, NotFoundError,
                                  PermissionDeniedError, ResourceExhaustedError,
                                  UnauthenticatedError, UnavailableError)
from lander_client import registration
from lander_client.heuristic import heuristic_actions, heuristic_continuous_actions
from lander_client.sb3 import SB3VecEnv, make_sb3_vec_env
from lander_client.spaces import HAVE_GYMNASIUM, AutoresetMode
from lander_client.vector_env import RemoteVectorEnv

# The one version source: pyproject.toml reads it from here.
__version__ = "0.1.0"

ENV_IDS = registration.ENV_NAMES


def _continuous(env_id: str, kwargs: Dict[str, Any]) -> bool:
    name = env_id.split(":")[-1]
    if name.startswith(registration.NAMESPACE + "/"):
        name = name[len(registration.NAMESPACE) + 1:]
    if name not in ENV_IDS:
        raise ValueError(f"unknown env id {env_id!r}: lander-server hosts "
                         f"{', '.join(ENV_IDS)} (also as {registration.env_id('<name>')})")
    return kwargs.pop("continuous", ENV_IDS[name])


def make_vec(env_id: str = "LunarLander-v3", num_envs: int = 1,
             vectorization_mode: Optional[str] = None,
             vector_kwargs: Optional[Dict[str, Any]] = None, wrappers: Optional[Sequence[Any]] = None,
             *, address: str = DEFAULT_ADDRESS, **kwargs: Any) -> RemoteVectorEnv:
    """gymnasium.make_vec's signature: a RemoteVectorEnv of `num_envs` envs of `env_id`.
    vectorization_mode is accepted and ignored (the envs run in the server); vector_kwargs
    (e.g. {"autoreset_mode": ...}) are passed on; per-env wrappers cannot run remotely."""
    if wrappers:
        raise ValueError("per-env wrappers cannot run inside lander-server: wrap the vector "
                         "env instead (Gymnasium's vector wrappers)")
    continuous = _continuous(env_id, kwargs)
    return RemoteVectorEnv(num_envs, address, continuous=continuous, **dict(vector_kwargs or {}),
                           **kwargs)


def make(env_id: str = "LunarLander-v3", address: str = DEFAULT_ADDRESS, **kwargs: Any) -> RemoteEnv:
    """gymnasium.make's shape: a RemoteEnv of `env_id`."""
    continuous = _continuous(env_id, kwargs)
    return RemoteEnv(address, continuous=continuous, **kwargs)


registration.register_envs()

__all__ = [
    "AbortedError", "AutoresetMode", "ConnectionOptions", "DEFAULT_ADDRESS",
    "DeadlineExceededError", "FailedPreconditionError", "HAVE_GYMNASIUM", "InvalidArgumentError",
    "LanderError", "NotFoundError", "PermissionDeniedError", "RemoteEnv", "RemoteVectorEnv",
    "ResourceExhaustedError", "SB3VecEnv", "UnauthenticatedError", "UnavailableError",
    "heuristic_actions", "heuristic_continuous_actions", "make", "make_sb3_vec_env", "make_vec",
]
