# Copyright 2026 The Lunar Lander Service Authors.
"""With gymnasium (and stable_baselines3) importable, the envs derive from their base classes
and use their spaces, importing lander_client registers its ids once, and reset(seed) seeds
np_random through gymnasium.utils.seeding. Neither is a Debian package, so this runs lander_client in a child
process against stand-in modules that have just the names lander_client uses; it proves the
plumbing of that path, not compatibility with a particular Gymnasium release."""

import os
import subprocess
import sys
import tempfile
import textwrap
import unittest

from lander_test_server import ServerProcess

FAKE_GYMNASIUM = {
    "gymnasium/__init__.py": """
        from gymnasium import spaces, vector
        from gymnasium.envs.registration import registry, register
        class Env:
            metadata = {}
            _np_random = None
    """,
    "gymnasium/envs/__init__.py": "",
    "gymnasium/envs/registration.py": """
        import dataclasses
        @dataclasses.dataclass
        class EnvSpec:
            id: str
            entry_point: object = None
            reward_threshold: object = None
            nondeterministic: bool = False
            max_episode_steps: object = None
            kwargs: dict = dataclasses.field(default_factory=dict)
            vector_entry_point: object = None
        registry = {}
        def register(id, **kwargs):
            assert id not in registry, id
            registry[id] = EnvSpec(id=id, **kwargs)
    """,
    "gymnasium/utils/__init__.py": "",
    "gymnasium/utils/seeding.py": """
        import numpy as np
        def np_random(seed=None):
            seq = np.random.SeedSequence(seed)
            return np.random.Generator(np.random.PCG64(seq)), seq.entropy
    """,
    "gymnasium/spaces.py": """
        import numpy as np
        class Box:
            def __init__(self, low, high, shape=None, dtype=np.float32):
                self.low, self.high = np.asarray(low, dtype), np.asarray(high, dtype)
                self.shape, self.dtype = self.low.shape, np.dtype(dtype)
        class Discrete:
            def __init__(self, n):
                self.n, self.shape, self.dtype = n, (), np.dtype(np.int64)
        class MultiDiscrete:
            def __init__(self, nvec):
                self.nvec = np.asarray(nvec)
                self.shape = self.nvec.shape
    """,
    "gymnasium/vector/__init__.py": """
        import enum
        from gymnasium.vector import utils
        class VectorEnv:
            metadata = {}
        class AutoresetMode(enum.Enum):
            NEXT_STEP = "NextStep"
            SAME_STEP = "SameStep"
            DISABLED = "Disabled"
    """,
    "gymnasium/vector/utils.py": """
        import numpy as np
        from gymnasium import spaces
        def batch_space(space, n):
            if isinstance(space, spaces.Discrete):
                return spaces.MultiDiscrete([space.n] * n)
            return spaces.Box(np.stack([space.low] * n), np.stack([space.high] * n))
    """,
    "stable_baselines3/__init__.py": "",
    "stable_baselines3/common/__init__.py": "",
    "stable_baselines3/common/vec_env.py": """
        class VecEnv:
            def __init__(self, num_envs, observation_space, action_space):
                self.num_envs = num_envs
                self.observation_space, self.action_space = observation_space, action_space
                self.reset_infos = [{} for _ in range(num_envs)]
                self._seeds = [None] * num_envs
                self._options = [{} for _ in range(num_envs)]
                self.render_mode = self.get_attr("render_mode")[0]
    """,
}

CHECK = """
    import gymnasium, gymnasium.spaces, gymnasium.vector
    import stable_baselines3.common.vec_env as sb3
    import lander_client as lc
    assert lc.HAVE_GYMNASIUM
    assert lc.AutoresetMode is gymnasium.vector.AutoresetMode
    with lc.RemoteVectorEnv(3, ADDRESS, autoreset_mode="SAME_STEP") as envs:
        assert isinstance(envs, gymnasium.vector.VectorEnv)
        assert type(envs.single_observation_space) is gymnasium.spaces.Box
        assert type(envs.single_action_space) is gymnasium.spaces.Discrete
        assert type(envs.action_space) is gymnasium.spaces.MultiDiscrete
        assert envs.metadata["autoreset_mode"] is gymnasium.vector.AutoresetMode.SAME_STEP
        obs, _ = envs.reset(seed=0)
        envs.step([0, 1, 2])
        venv = envs.to_sb3()
        assert isinstance(venv, sb3.VecEnv) and venv.render_mode is None
        assert venv.reset().shape == (3, 8)
    with lc.RemoteEnv(ADDRESS, continuous=True) as env:
        assert isinstance(env, gymnasium.Env)
        assert type(env.action_space) is gymnasium.spaces.Box
        env.reset(seed=0)
        # Seeded by the module gymnasium.Env.reset uses, a spec that makes another like it.
        assert env._np_random_seed == 0, env._np_random_seed
        assert env.spec.id == "lander_client/LunarLanderContinuous-v3", env.spec
        assert env.spec.kwargs == {"address": ADDRESS, "continuous": True}, env.spec.kwargs
        assert env.spec.max_episode_steps == 1000
    registry = gymnasium.registry
    assert set(registry) == {"lander_client/LunarLander-v3",
                             "lander_client/LunarLanderContinuous-v3"}, registry
    spec = registry["lander_client/LunarLander-v3"]
    assert spec.entry_point == "lander_client.env:RemoteEnv"
    assert spec.vector_entry_point == "lander_client.vector_env:RemoteVectorEnv"
    assert spec.kwargs == {"continuous": False} and spec.max_episode_steps == 1000
    import importlib
    importlib.reload(lc)  # importing again registers nothing twice (register asserts)
    assert lc.registration.register_envs() == []
    print("gymnasium path ok")
"""


class GymnasiumPathTest(unittest.TestCase):

    def test_with_stand_in_gymnasium_and_sb3(self):
        server = ServerProcess()
        try:
            with tempfile.TemporaryDirectory() as tmp:
                for path, text in FAKE_GYMNASIUM.items():
                    os.makedirs(os.path.dirname(os.path.join(tmp, path)), exist_ok=True)
                    with open(os.path.join(tmp, path), "w") as f:
                        f.write(textwrap.dedent(text))
                env = dict(os.environ,
                           PYTHONPATH=tmp + os.pathsep + os.environ.get("PYTHONPATH", ""))
                script = f"ADDRESS = {server.address!r}\n" + textwrap.dedent(CHECK)
                result = subprocess.run([sys.executable, "-c", script], env=env,
                                        capture_output=True, text=True, timeout=120)
        finally:
            server.stop()
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("gymnasium path ok", result.stdout)


if __name__ == "__main__":
    unittest.main()
