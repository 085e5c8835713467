# Copyright 2026 The Lunar Lander Service Authors.
"""The Gymnasium ids of lander-server's envs, registered when Gymnasium is importable.

    import gymnasium, lander_client
    env = gymnasium.make("lander_client/LunarLander-v3", address="127.0.0.1:50051")
    envs = gymnasium.make_vec("lander_client/LunarLanderContinuous-v3", num_envs=64,
                              address="127.0.0.1:50051")
    env = gymnasium.make("lander_client:lander_client/LunarLander-v3")  # imports, then makes

`import lander_client` registers them (register_envs is idempotent). Each id has an
entry_point (RemoteEnv, for gymnasium.make) and a vector_entry_point (RemoteVectorEnv, which
gymnasium.make_vec picks by default: the envs are stepped in the server as one batch).
"""

from __future__ import annotations

from typing import Any, Dict, List

from lander_client import spaces

NAMESPACE = "lander_client"
# name -> continuous; the names (and versions) of Gymnasium's own envs.
ENV_NAMES: Dict[str, bool] = {"LunarLander-v3": False, "LunarLanderContinuous-v3": True}
MAX_EPISODE_STEPS = 1000  # gymnasium's LunarLander-v3 registration
REWARD_THRESHOLD = 200.0
ENTRY_POINT = "lander_client.env:RemoteEnv"
VECTOR_ENTRY_POINT = "lander_client.vector_env:RemoteVectorEnv"


def env_id(name: str) -> str:
    """The namespaced id of `name`: "lander_client/LunarLander-v3"."""
    return f"{NAMESPACE}/{name}"


def register_arguments(name: str) -> Dict[str, Any]:
    """The keyword arguments gymnasium.register gets for env `name` (one of ENV_NAMES)."""
    return {
        "id": env_id(name),
        "entry_point": ENTRY_POINT,
        "vector_entry_point": VECTOR_ENTRY_POINT,
        "max_episode_steps": MAX_EPISODE_STEPS,
        "reward_threshold": REWARD_THRESHOLD,
        # reset(seed=s) gives the same episode every time (the server's Box2D is deterministic).
        "nondeterministic": False,
        "kwargs": {"continuous": ENV_NAMES[name]},
    }


def register_envs() -> List[str]:
    """Registers the ids with Gymnasium's registry (nothing without Gymnasium); ids already
    registered are left as they are. Returns the ids this call registered."""
    if not spaces.HAVE_GYMNASIUM:
        return []
    import gymnasium  # pragma: no cover - not importable in the tests

    added = []
    for name in ENV_NAMES:
        arguments = register_arguments(name)
        if arguments["id"] not in gymnasium.registry:
            gymnasium.register(**arguments)
            added.append(arguments["id"])
    return added


def direct_spec(continuous: bool, kwargs: Dict[str, Any], max_episode_steps: int) -> Any:
    """The EnvSpec of a RemoteEnv made directly (not through gymnasium.make), so that
    spec.make(), Gymnasium's checker and wrappers can make more like it; None without
    Gymnasium."""
    if not spaces.HAVE_GYMNASIUM:
        return None
    from gymnasium.envs.registration import EnvSpec  # pragma: no cover

    name = "LunarLanderContinuous-v3" if continuous else "LunarLander-v3"
    arguments = register_arguments(name)
    arguments["kwargs"] = dict(kwargs, continuous=continuous)
    arguments["max_episode_steps"] = max_episode_steps
    return EnvSpec(**arguments)
