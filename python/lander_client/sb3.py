# Copyright 2026 The Lunar Lander Service Authors.
"""SB3VecEnv: a RemoteVectorEnv in Stable-Baselines3's VecEnv API, as DummyVecEnv presents
gymnasium envs (SB3 2.x):

- observation_space / action_space are the *single* env's spaces; num_envs the count;
- reset() -> observations only (infos in .reset_infos); seeds from seed(s) (env i gets
  s + i) and options from set_options() apply to the next reset only;
- step_async(actions) / step_wait() -> (observations, rewards float32, dones bool,
  infos: a list of dicts). Every info has "TimeLimit.truncated" (truncated and not
  terminated); a finished env's info has "terminal_observation" (its last observation) and
  its row of observations is already the next episode's first one;
- get_attr / set_attr / env_method / env_is_wrapped / get_images / render / close.

It needs the vector made with autoreset_mode=SAME_STEP (make_sb3_vec_env does that). When
stable_baselines3 is importable the class derives from its VecEnv.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
from numpy.typing import ArrayLike

from lander_client import spaces
from lander_client._stream_owner import StreamOwner
from lander_client.vector_env import RemoteVectorEnv

try:  # pragma: no cover - SB3 is not a Debian package
    from stable_baselines3.common.vec_env import VecEnv as _VecEnvBase
    HAVE_SB3 = True
except ImportError:
    _VecEnvBase = object
    HAVE_SB3 = False

# Per-env attributes get_attr can read.
_ENV_ATTRIBUTES = ("observation_space", "action_space", "render_mode", "metadata",
                   "max_episode_steps", "continuous", "spec")


def make_sb3_vec_env(num_envs: int, address: str = "127.0.0.1:50051", **kwargs: Any) -> SB3VecEnv:
    """A new RemoteVectorEnv in SAME_STEP mode, wrapped for SB3."""
    return SB3VecEnv(RemoteVectorEnv(num_envs, address,
                                     autoreset_mode=spaces.AutoresetMode.SAME_STEP, **kwargs))


def tile_images(images: ArrayLike) -> np.ndarray:
    """The frames on a near-square grid (as SB3's tile_images): one (H*rows, W*cols, 3)."""
    images = np.asarray(images)
    n, h, w, c = images.shape
    cols = int(np.ceil(np.sqrt(n)))
    rows = int(np.ceil(n / cols))
    padded = np.concatenate([images, np.zeros((rows * cols - n, h, w, c), images.dtype)])
    return padded.reshape(rows, cols, h, w, c).transpose(0, 2, 1, 3, 4).reshape(
        rows * h, cols * w, c)


class SB3VecEnv(StreamOwner, _VecEnvBase):
    """`venv` (a RemoteVectorEnv made with autoreset_mode=SAME_STEP) as an SB3 VecEnv."""

    def __init__(self, venv):
        if venv.autoreset_mode is not spaces.AutoresetMode.SAME_STEP:
            raise ValueError("SB3's VecEnv resets finished envs within the step: make the "
                             "RemoteVectorEnv with autoreset_mode=AutoresetMode.SAME_STEP "
                             "(or use make_sb3_vec_env)")
        self.venv = venv
        n = venv.num_envs
        if HAVE_SB3:  # pragma: no cover
            _VecEnvBase.__init__(self, n, venv.single_observation_space, venv.single_action_space)
        else:
            self.num_envs = n
            self.observation_space = venv.single_observation_space
            self.action_space = venv.single_action_space
            self.reset_infos = [{} for _ in range(n)]
            self._seeds = [None] * n
            self._options = [{} for _ in range(n)]
            self.render_mode = venv.render_mode
            self.metadata = {"render_modes": ["rgb_array"],
                             "render_fps": venv.metadata["render_fps"]}
        self._actions = None

    # ---- the VecEnv API ---------------------------------------------------------------------

    def seed(self, seed: Optional[int] = None) -> List[Optional[int]]:
        """Seeds the next reset: env i gets seed + i (a random seed when None). Returns the
        seeds."""
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))
        self._seeds = [seed + i for i in range(self.num_envs)]
        return self._seeds

    def set_options(self, options: Any = None) -> None:
        """Options for the next reset (LunarLander takes none; kept for the API)."""
        options = options or {}
        self._options = (list(options) if isinstance(options, list) else
                         [dict(options) for _ in range(self.num_envs)])

    def reset(self) -> np.ndarray:
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        obs, _ = self.venv.reset(seed=seeds)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._seeds = [None] * self.num_envs
        self._options = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(actions)

    def step_wait(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, List[Dict[str, Any]]]:
        obs, rewards, terminated, truncated, infos = self.venv.step_wait()
        dones = terminated | truncated
        step_infos = [{"TimeLimit.truncated": bool(truncated[i] and not terminated[i])}
                      for i in range(self.num_envs)]
        if infos:
            final_obs = infos["final_obs"]
            for i in np.flatnonzero(infos["_final_obs"]):
                step_infos[i]["terminal_observation"] = final_obs[i]
                self.reset_infos[i] = {}
        return obs, rewards.astype(np.float32), dones, step_infos

    def step(self, actions: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 List[Dict[str, Any]]]:
        self.step_async(actions)
        return self.step_wait()

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices):
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, (int, np.integer)):
            return [int(indices)]
        return list(indices)

    def get_attr(self, attr_name: str, indices: Any = None) -> List[Any]:
        """The value of a per-env attribute (one of _ENV_ATTRIBUTES) for each index."""
        if attr_name not in _ENV_ATTRIBUTES:
            raise AttributeError(f"remote envs have no attribute {attr_name!r}; readable: "
                                 f"{', '.join(_ENV_ATTRIBUTES)}")
        if attr_name in ("observation_space", "action_space"):
            value = getattr(self.venv, "single_" + attr_name)
        elif attr_name == "metadata":
            value = {k: v for k, v in self.venv.metadata.items() if k != "autoreset_mode"}
        else:
            value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        raise AttributeError(f"cannot set {attr_name!r} on remote envs: they live in "
                             f"lander-server; make a new vector with the options you want")

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                   **method_kwargs: Any) -> List[Any]:
        """Only "render" is meaningful remotely: the frames of the given envs."""
        if method_name != "render":
            raise AttributeError(f"remote envs have no method {method_name!r} callable "
                                 f"through env_method (only 'render')")
        frames = self.venv.render()
        return [frames[i] for i in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> List[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[Optional[np.ndarray]]:
        """One frame per env, or Nones when the vector was made without rgb_array."""
        if self.venv.render_mode != "rgb_array":
            return [None] * self.num_envs
        return list(self.venv.render())

    def render(self, mode: Optional[str] = None) -> Optional[np.ndarray]:
        """All frames tiled into one image (SB3's VecEnv.render for "rgb_array")."""
        images = self.get_images()
        if images[0] is None:
            return None
        return tile_images(images)

    @property
    def stats(self):
        """What resumption did (lander_client._journal.ResumeStats): see RemoteVectorEnv."""
        return self.venv.stats

    @property
    def unwrapped(self) -> SB3VecEnv:
        return self

